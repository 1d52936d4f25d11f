#include "services/cli.h"

#include <algorithm>
#include <cstdlib>
#include <set>
#include <iostream>
#include <sstream>

namespace armtwin::services {
namespace {

// Optimal string alignment distance: insertions, deletions, substitutions
// and swaps of two neighbours ("--domian" is one from "--domain").
std::size_t Distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[a.size()][b.size()];
}

std::vector<const CLI::App*> AllSubcommands(const CLI::App& app) {
  return app.get_subcommands([](const CLI::App*) { return true; });
}

bool IsPositional(const CLI::Option& option) { return option.get_lnames().empty() && option.get_snames().empty(); }

// The option `name` ("--twin", "-h") names in `app`, or null.
const CLI::Option* FindOption(const CLI::App& app, const std::string& name) {
  for (const CLI::Option* option : app.get_options()) {
    for (const std::string& l : option->get_lnames()) {
      if (name == "--" + l) return option;
    }
    for (const std::string& s : option->get_snames()) {
      if (name == "-" + s) return option;
    }
  }
  return nullptr;
}

std::vector<std::string> LongNames(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* option : app.get_options()) {
    for (const std::string& l : option->get_lnames()) names.push_back("--" + l);
  }
  return names;
}

std::string Joined(const std::vector<std::string>& names, const std::string& separator) {
  std::string text;
  for (const std::string& n : names) text += (text.empty() ? "" : separator) + n;
  return text;
}

std::string Path(const std::string& tool, const CLI::App& app) {
  std::string path = app.get_name();
  for (const CLI::App* up = app.get_parent(); up != nullptr; up = up->get_parent()) {
    path = (up->get_parent() == nullptr ? tool : up->get_name()) + " " + path;
  }
  return app.get_parent() == nullptr ? tool : path;
}

struct Mistake {
  std::string what;
  const CLI::App* where = nullptr;
};

// Reads the command line as CLI11 would, only far enough to find the first
// option or subcommand it does not know, and the nearest one it does.
std::optional<Mistake> FindMistake(const CLI::App& app, const std::string& tool, int argc, const char* const* argv) {
  const CLI::App* current = &app;
  bool value_next = false;
  for (int i = 1; i < argc; ++i) {
    const std::string token = argv[i];
    if (token == "--") break;
    if (value_next) {  // an option's value, whatever it looks like ("-1,0,0")
      value_next = false;
      continue;
    }
    if (token.size() > 1 && token[0] == '-') {
      const std::string name = token.substr(0, token.find('='));
      const CLI::Option* option = FindOption(*current, name);
      if (option == nullptr) {
        const std::string near = Nearest(name, LongNames(*current));
        return Mistake{"unknown option '" + name + "' for '" + Path(tool, *current) + "'" +
                           (near.empty() ? "" : " (did you mean '" + near + "'?)"),
                       current};
      }
      value_next = option->get_type_size_max() > 0 && token.find('=') == std::string::npos;
      continue;
    }
    const std::vector<const CLI::App*> subs = AllSubcommands(*current);
    if (subs.empty()) continue;
    const auto sub = std::find_if(subs.begin(), subs.end(), [&](const CLI::App* s) { return s->check_name(token); });
    if (sub != subs.end()) {
      current = *sub;
      continue;
    }
    const auto options = current->get_options();
    if (std::any_of(options.begin(), options.end(), [](const CLI::Option* o) { return IsPositional(*o); })) continue;
    std::vector<std::string> names;
    for (const CLI::App* s : subs) names.push_back(s->get_name());
    const std::string near = Nearest(token, names);
    return Mistake{"'" + token + "' is not a subcommand of " + Path(tool, *current) +
                       (near.empty() ? "" : " (did you mean '" + near + "'?)") + "; its subcommands: " +
                       Joined(names, ", "),
                   current};
  }
  const std::vector<const CLI::App*> subs = AllSubcommands(*current);
  if (!subs.empty() && current->get_require_subcommand_min() > 0) {
    std::vector<std::string> names;
    for (const CLI::App* s : subs) names.push_back(s->get_name());
    return Mistake{Path(tool, *current) + " needs a subcommand: " + Joined(names, ", "), current};
  }
  return std::nullopt;
}

// The deepest subcommand the parse selected.
const CLI::App& Selected(const CLI::App& app) {
  const CLI::App* current = &app;
  for (;;) {
    const auto chosen = current->get_subcommands();
    if (chosen.empty()) return *current;
    current = chosen.front();
  }
}

std::string Cell(std::string text) {
  std::string out;
  for (const char c : text) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}

std::string Names(const std::set<CLI::Option*>& options) {
  std::vector<std::string> names;
  for (const CLI::Option* o : options) names.push_back("`" + o->get_name() + "`");
  std::sort(names.begin(), names.end());
  return Joined(names, ", ");
}

}  // namespace

std::string Nearest(const std::string& word, const std::vector<std::string>& names) {
  const std::size_t allowed = std::max<std::size_t>(1, word.size() / 3);
  std::string best;
  std::size_t best_distance = allowed + 1;
  for (const std::string& name : names) {
    const std::size_t d = Distance(word, name);
    if (d < best_distance) {
      best = name;
      best_distance = d;
    }
  }
  return best;
}

std::string OptionTable(const CLI::App& app) {
  std::ostringstream out;
  out << "| option | default | what |\n| --- | --- | --- |\n";
  for (const CLI::Option* option : app.get_options()) {
    if (option->get_name() == "--help") continue;
    std::string name = option->get_name();
    const std::string type = option->get_type_name();
    if (option->get_type_size_max() > 0 && !type.empty()) {
      name += IsPositional(*option) ? "" : " " + type;
      if (option->get_expected_max() > 1) name += " ...";
    }
    const std::string fallback = option->get_default_str();
    std::string what = option->get_description();
    if (!option->get_needs().empty()) what += "; needs " + Names(option->get_needs());
    if (!option->get_excludes().empty()) what += "; not with " + Names(option->get_excludes());
    out << "| `" << Cell(name) << "` | "
        << (option->get_required() ? "required" : fallback.empty() ? "" : "`" + Cell(fallback) + "`") << " | "
        << Cell(what) << " |\n";
  }
  return out.str();
}

std::optional<int> ParseCommandLine(CLI::App& app, int argc, const char* const* argv) {
  std::string tool = argc > 0 ? argv[0] : "armtwin";
  tool = tool.substr(tool.find_last_of('/') + 1);
  try {
    app.parse(argc, argv);
    return std::nullopt;
  } catch (const CLI::CallForHelp& e) {
    const char* format = std::getenv("ARMTWIN_HELP_FORMAT");
    if (format != nullptr && std::string(format) == "markdown") {
      std::cout << OptionTable(Selected(app));
      return 0;
    }
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    const std::optional<Mistake> mistake = FindMistake(app, tool, argc, argv);
    const CLI::App& where = mistake ? *mistake->where : Selected(app);
    std::cerr << tool << ": error: " << (mistake ? mistake->what : std::string(e.what())) << "\n"
              << "Run '" << Path(tool, where) << " --help' for its options.\n";
    return kExitUsage;
  }
}

}  // namespace armtwin::services
