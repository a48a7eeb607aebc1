# Docs that stand alone: every repository path a README or a code comment cites exists
# (check_references.py says what counts as a cited path), and the checker itself reports a
# planted tree's dangling references and nothing else; every script answers --help with its
# header. Host only (a few seconds).
if(CMAKE_CROSSCOMPILING)
  return()
endif()
find_package(Python3 COMPONENTS Interpreter QUIET)
if(NOT Python3_Interpreter_FOUND)
  quadfx_note_component("docs tests" "NOT built" "(no Python 3)")
  return()
endif()
add_test(NAME docs.cited_paths_exist
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_references.py ${PROJECT_SOURCE_DIR})
add_test(NAME docs.checker_finds_planted_references
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_check_references.sh ${Python3_EXECUTABLE}
          ${CMAKE_CURRENT_SOURCE_DIR}/check_references.py ${CMAKE_CURRENT_BINARY_DIR}/planted)
set_tests_properties(docs.cited_paths_exist docs.checker_finds_planted_references PROPERTIES LABELS unit TIMEOUT 60)
add_test(NAME docs.scripts_answer_help
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_scripts_help.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.scripts_answer_help PROPERTIES LABELS unit TIMEOUT 120)
