#include "recipe_stages.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <stdexcept>

namespace quadfx::train {
namespace {

std::vector<std::string> strings(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array()) throw std::runtime_error(where + " missing or not a list");
  std::vector<std::string> out;
  for (const auto& a : j) {
    if (!a.is_string()) throw std::runtime_error(where + ": every entry must be a string");
    out.push_back(a.get<std::string>());
  }
  return out;
}

}  // namespace

const RecipeStage* RecipeStages::find(const std::string& name) const {
  for (const RecipeStage& s : stages) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

std::string RecipeStages::names() const {
  std::string out;
  for (const RecipeStage& s : stages) out += (out.empty() ? "" : ", ") + s.name;
  return out;
}

RecipeStages recipe_stages(const nlohmann::json& recipe, const std::string& where) {
  const std::string at = "recipe " + where + ": ";
  if (!recipe.is_object()) throw std::runtime_error(at + "not a JSON object");
  RecipeStages r;
  r.shared = strings(recipe.value("policy", nlohmann::json()), at + "'policy'");
  if (recipe.contains("values")) {
    if (!recipe["values"].is_object()) throw std::runtime_error(at + "'values' is not an object");
    for (const auto& kv : recipe["values"].items()) {
      if (!kv.value().is_string()) throw std::runtime_error(at + "values." + kv.key() + " is not a string");
      r.values[kv.key()] = kv.value().get<std::string>();
    }
  }
  if (!recipe.contains("stages") || !recipe["stages"].is_array()) {
    throw std::runtime_error(at + "'stages' missing or not a list");
  }
  std::set<std::string> names;
  int last = 0;
  for (size_t i = 0; i < recipe["stages"].size(); ++i) {
    const auto& j = recipe["stages"][i];
    const std::string entry = at + "stages[" + std::to_string(i) + "]";
    RecipeStage s;
    for (const char* key : {"name", "run", "until_env"}) {
      if (!j.is_object() || !j.contains(key) || !j[key].is_string()) {
        throw std::runtime_error(entry + ": '" + key + "' missing or not a string");
      }
    }
    if (!j.contains("until") || !j["until"].is_number_integer()) {
      throw std::runtime_error(entry + ": 'until' missing or not an integer");
    }
    s.name = j["name"].get<std::string>();
    s.run = j["run"].get<std::string>();
    s.until_env = j["until_env"].get<std::string>();
    s.until = j["until"].get<int>();
    s.args = strings(j.value("args", nlohmann::json()), entry + " (" + s.name + "): 'args'");
    if (!names.insert(s.name).second) throw std::runtime_error(entry + ": stage name '" + s.name + "' repeated");
    if (s.until <= last) {
      throw std::runtime_error(entry + " (" + s.name + "): until " + std::to_string(s.until) +
                               " not above the previous stage's " + std::to_string(last));
    }
    last = s.until;
    r.stages.push_back(std::move(s));
  }
  return r;
}

int stage_until(const RecipeStage& s) {
  const char* v = std::getenv(s.until_env.c_str());
  if (v == nullptr || *v == '\0') return s.until;
  char* end = nullptr;
  errno = 0;
  const long n = std::strtol(v, &end, 10);
  if (*end != '\0' || errno != 0 || n < 1 || n > 1000000) {
    throw std::runtime_error("stage " + s.name + ": " + s.until_env + "='" + v +
                             "' is not an iteration count (1 .. 1000000)");
  }
  return static_cast<int>(n);
}

std::vector<std::string> stage_args(const RecipeStages& r, const RecipeStage& s,
                                    const std::map<std::string, std::string>& values) {
  std::vector<std::string> out;
  for (const std::vector<std::string>* list : {&r.shared, &s.args}) {
    for (const std::string& a : *list) {
      std::string text;
      size_t pos = 0;
      while (true) {
        const size_t open = a.find('{', pos);
        const size_t close = open == std::string::npos ? open : a.find('}', open);
        if (close == std::string::npos) break;
        const std::string key = a.substr(open + 1, close - open - 1);
        const auto v = values.find(key);
        if (v == values.end()) throw std::runtime_error("stage " + s.name + ": no value for {" + key + "} in '" + a + "'");
        text += a.substr(pos, open - pos) + v->second;
        pos = close + 1;
      }
      out.push_back(text + a.substr(pos));
    }
  }
  return out;
}

int expand_stage(const StageRequest& sr, const nlohmann::json& recipe, const std::string& where, bool out_given,
                 const std::string& codegen, int argc, char** argv, std::vector<std::string>& out) {
  try {
    const RecipeStages r = recipe_stages(recipe, where);
    if (sr.list) {
      for (const RecipeStage& s : r.stages) {
        std::printf("%s %s %d %s\n", s.name.c_str(), s.run.c_str(), stage_until(s), s.until_env.c_str());
      }
      return 0;
    }
    const RecipeStage* s = r.find(sr.name);
    if (s == nullptr) {
      std::fprintf(stderr, "quadfx-train policy: --stage %s: no such stage in %s; the stages: %s\n", sr.name.c_str(),
                   where.c_str(), r.names().c_str());
      return 2;
    }
    if (out_given) {
      std::fprintf(stderr, "quadfx-train policy: --stage runs in <run-dir>/%s: give --run-dir, not --out\n", s->run.c_str());
      return 2;
    }
    const std::string run = sr.run_dir;
    std::map<std::string, std::string> values = r.values;
    values["run"] = run;
    values["weights"] = run + "/weights";
    values["generated"] = run + "/generated";
    values["codegen"] = codegen;
    for (const std::string& kv : sr.values) {
      const size_t eq = kv.find('=');
      if (eq == std::string::npos || eq == 0 || values.count(kv.substr(0, eq)) == 0) {
        std::string keys;
        for (const auto& v : values) keys += (keys.empty() ? "" : ", ") + v.first;
        std::fprintf(stderr, "quadfx-train policy: --value '%s': not KEY=VALUE with KEY one of %s\n", kv.c_str(),
                     keys.c_str());
        return 2;
      }
      values[kv.substr(0, eq)] = kv.substr(eq + 1);
    }
    const std::string folder = run + "/" + s->run;
    out = {argv[0], "policy"};
    for (std::string& a : stage_args(r, *s, values)) out.push_back(std::move(a));
    out.insert(out.end(), {"--iterations", std::to_string(stage_until(*s))});
    if (std::filesystem::exists(folder + "/checkpoint.pt")) out.push_back("--resume");
    out.insert(out.end(), {"--out", folder});
    int k = 1;
    while (k < argc && std::string(argv[k]) != "policy") ++k;
    for (++k; k < argc; ++k) out.push_back(argv[k]);
    return -1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "quadfx-train policy: %s\n", e.what());
    return 2;
  }
}

std::vector<std::string> last_occurrences(const std::vector<std::string>& argv,
                                          const std::function<bool(const std::string&)>& single_valued) {
  // The arguments after argv[0] as (option, its value tokens) groups.
  std::vector<std::vector<std::string>> groups;
  for (size_t k = 1; k < argv.size(); ++k) {
    if (argv[k].rfind("--", 0) == 0 || groups.empty()) {
      groups.push_back({argv[k]});
    } else {
      groups.back().push_back(argv[k]);
    }
  }
  auto name_of = [](const std::string& opt) { return opt.substr(0, opt.find('=')); };
  std::vector<std::string> out{argv.empty() ? std::string() : argv[0]};
  for (size_t g = 0; g < groups.size(); ++g) {
    const std::string name = name_of(groups[g][0]);
    bool later = false;
    if (name.rfind("--", 0) == 0 && single_valued(name)) {
      for (size_t h = g + 1; h < groups.size() && !later; ++h) later = name_of(groups[h][0]) == name;
    }
    if (!later) out.insert(out.end(), groups[g].begin(), groups[g].end());
  }
  return out;
}

std::string stage_command_line(const std::vector<std::string>& argv) {
  std::string line = "quadfx-train";
  for (size_t k = 1; k < argv.size(); ++k) {
    const std::string& a = argv[k];
    if (a == "--dry-run") continue;
    if (a == "--stage" || a == "--run-dir" || a == "--value") {
      ++k;
      continue;
    }
    if (a.rfind("--stage=", 0) == 0 || a.rfind("--run-dir=", 0) == 0 || a.rfind("--value=", 0) == 0) continue;
    line += " " + a;
  }
  return line;
}

}  // namespace quadfx::train
