// The policy stages of the recipe (host_sim/train/recipe.json: "policy", "values", "stages"):
// what `quadfx-train policy --stage NAME` runs and `--list-stages` prints, and what
// regenerate-weights.sh runs through them. No LibTorch here.
#pragma once

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace quadfx::train {

struct RecipeStage {
  std::string name;               // unique in the recipe
  std::string run;                // run folder under the regeneration's RUN_DIR
  int until = 0;                  // trains until this iteration (exclusive), above the previous stage's
  std::string until_env;          // environment variable that moves `until`
  std::vector<std::string> args;  // quadfx-train policy options, with {KEY} placeholders
};

struct RecipeStages {
  std::vector<std::string> shared;            // "policy": options every stage passes first
  std::map<std::string, std::string> values;  // "values": placeholder defaults ({fall})
  std::vector<RecipeStage> stages;
  /// The stage called `name`; nullptr when there is none.
  const RecipeStage* find(const std::string& name) const;
  /// "a, b, c": every stage's name, in order.
  std::string names() const;
};

/// The recipe's stages; throws std::runtime_error naming `where` and the entry on a malformed
/// one (a missing or mistyped field, a repeated name, an `until` not above the previous one).
RecipeStages recipe_stages(const nlohmann::json& recipe, const std::string& where);

/// The stage's `until`, or the value of its `until_env` variable when that is set (a positive
/// integer; anything else throws std::runtime_error naming the variable).
int stage_until(const RecipeStage& s);

/// The stage's command line: the shared options, then its own, each {KEY} replaced by
/// values[KEY]; throws std::runtime_error naming the stage and the key when one has no value.
std::vector<std::string> stage_args(const RecipeStages& r, const RecipeStage& s,
                                    const std::map<std::string, std::string>& values);

/// `quadfx-train policy --stage NAME` / `--list-stages` as given on the command line.
struct StageRequest {
  std::string name;
  bool list = false, dry_run = false;
  std::string run_dir = "runs/regen";
  std::vector<std::string> values;  // KEY=VALUE
};

/// --list-stages: prints the stages of `recipe` (read from `where`), returns 0. --stage: fills
/// `out` with the command line to parse instead of argv (argv[0], "policy", the stage's options,
/// --iterations, --resume when its folder has a checkpoint, --out, then argv's after `policy`,
/// which win) and returns -1. A bad request (unknown stage, --out given, a --value that is not
/// KEY=VALUE of a known key, a malformed recipe) is one line on stderr and 2.
int expand_stage(const StageRequest& request, const nlohmann::json& recipe, const std::string& where, bool out_given,
                 const std::string& codegen, int argc, char** argv, std::vector<std::string>& out);

/// Such a command line with every option that `single_valued` names (given at most once on a
/// plain command line) at its last occurrence only, with its values: an option given after
/// --stage replaces the stage's, and the file checks of the replaced value are never run.
std::vector<std::string> last_occurrences(const std::vector<std::string>& argv,
                                          const std::function<bool(const std::string&)>& single_valued);

/// "quadfx-train policy ..." from such a command line, without --stage, --run-dir, --value and
/// --dry-run (what `--dry-run` prints).
std::string stage_command_line(const std::vector<std::string>& argv);

}  // namespace quadfx::train
