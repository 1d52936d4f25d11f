#pragma once

/// @file
/// The command line of every executable, read one way: help on stdout with
/// exit 0, and a mistake named on stderr with the closest option or
/// subcommand and exit kExitUsage (docs/tools.md, "Exit codes").
///
/// Usage, in place of CLI11_PARSE:
///
///     if (const auto code = ParseCommandLine(app, argc, argv)) return *code;
///
/// With ARMTWIN_HELP_FORMAT=markdown in the environment, --help prints
/// each option as a row of a Markdown table instead (OptionTable):
/// scripts/tools-doc.py writes docs/tools.md's option tables from it.

#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace armtwin::services {

/// The exit code of a command line that cannot be read (and of any other
/// bad input): the same for every tool.
constexpr int kExitUsage = 1;

/// Parses `argv` into `app` (whose subcommands must already be added).
/// @return nothing when the tool should run; otherwise the code to exit
///   with: 0 after --help, kExitUsage after a message naming the mistake.
std::optional<int> ParseCommandLine(CLI::App& app, int argc, const char* const* argv);

/// The name among `names` nearest to `word` (Damerau-Levenshtein, at most
/// a third of its length and at least one edit); "" when none is near.
std::string Nearest(const std::string& word, const std::vector<std::string>& names);

/// `app`'s options as the rows of a Markdown table: option, default
/// ("required" for one that must be given), what it does (with what it
/// needs and excludes). The header is included.
std::string OptionTable(const CLI::App& app);

}  // namespace armtwin::services
