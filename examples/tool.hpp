#pragma once
// What every lbl command-line tool does alike: flags that do not parse and
// parameters the library refuses both end with a message and exit status 2.
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <iostream>
#include <istream>
#include <iterator>
#include <map>
#include <memory>
#include <new>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <CLI/CLI.hpp>

#include <lbl/core/validate.hpp>
#include <lbl/io/atomic_file.hpp>

#include "out_of_memory.hpp"

namespace lbl::tool {

/// --threads: 0 keeps OpenMP's default; more than 4096 is refused (an absurd count makes the
/// OpenMP runtime fail inside its own thread creation, not with a message).
inline void set_threads(int threads) {
    require_in_range("--threads", threads, Range{0.0, 4096.0});
#ifdef _OPENMP
    if (threads > 0) omp_set_num_threads(threads);
#endif
}

/// A scene file (TOML) read with its line numbers, so that what is wrong is named with its line:
/// a line that is not `name = value`, a setting given twice, a setting with no value (`sigma-s =`
/// would otherwise be read as an empty string that a number's conversion turns into 0), and (in
/// parse()) a name that is no setting.
class SceneFileFormat : public CLI::ConfigTOML {
public:
    std::vector<CLI::ConfigItem> from_config(std::istream& input) const override {
        std::string text{std::istreambuf_iterator<char>(input), std::istreambuf_iterator<char>()};
        // A UTF-8 byte-order mark (some editors write one) is no part of the first name.
        if (text.starts_with("\xEF\xBB\xBF")) text.erase(0, 3);
        read_lines(text);
        // CLI11 joins a name set on adjacent lines into one setting of two values: refused here,
        // with the lines, however the lines lie and whatever the command line sets.
        for (const auto& [name, at] : lines_)
            if (at.size() > 1)
                throw CLI::ConversionError("the scene file sets " + name +
                                           (at.size() == 2 ? " twice" : " " + std::to_string(at.size()) + " times") +
                                           lines(name));
        std::istringstream copy(text);
        std::vector<CLI::ConfigItem> items = CLI::ConfigTOML::from_config(copy);
        for (const CLI::ConfigItem& item : items) {
            if (item.name == "++" || item.name == "--") continue;  // a section's start and end
            const std::string name = item.fullname();
            const bool empty = std::all_of(item.inputs.begin(), item.inputs.end(),
                                           [](const std::string& v) { return v.empty(); });
            if (empty) throw CLI::ConversionError("the scene file sets " + name + " to nothing" + lines(name));
        }
        return items;
    }

    /// " (line 3)" or " (lines 1 and 4)" for a name the last file read sets; empty when it does not.
    [[nodiscard]] std::string lines(const std::string& name) const {
        const auto found = lines_.find(name);
        if (found == lines_.end() || found->second.empty()) return {};
        const std::vector<int>& at = found->second;
        std::string s = at.size() == 1 ? " (line " : " (lines ";
        for (std::size_t i = 0; i < at.size(); ++i) {
            if (i > 0) s += i + 1 == at.size() ? " and " : ", ";
            s += std::to_string(at[i]);
        }
        return s + ")";
    }

private:
    static std::string trim(std::string_view v) {
        const auto first = v.find_first_not_of(" \t\r");
        if (first == std::string_view::npos) return {};
        return std::string(v.substr(first, v.find_last_not_of(" \t\r") - first + 1));
    }

    /// Each line is blank, a comment, a [section] or `name = value` (an array's value may go on
    /// over the lines up to its closing bracket); records the lines each name is set on.
    void read_lines(const std::string& text) const {
        lines_.clear();
        std::istringstream in(text);
        std::string line, section;
        int number = 0, open_brackets = 0, array_start = 0;
        while (std::getline(in, line)) {
            ++number;
            const std::string t = trim(line);
            if (open_brackets > 0) {
                open_brackets += int(std::count(t.begin(), t.end(), '[')) - int(std::count(t.begin(), t.end(), ']'));
                continue;
            }
            if (t.empty() || t[0] == '#' || t[0] == ';') continue;
            auto at = [&](const std::string& why) {
                return CLI::ConversionError("scene file line " + std::to_string(number) + ": " + why);
            };
            if (t[0] == '[') {
                if (t.back() != ']') throw at("a section header '" + t + "' without its closing ]");
                section = trim(std::string_view(t).substr(1, t.size() - 2));
                if (section == "default") section.clear();
                continue;
            }
            const auto equals = t.find('=');
            if (equals == std::string::npos) throw at("expected name = value, not '" + t + "'");
            std::string name = trim(std::string_view(t).substr(0, equals));
            if (name.empty()) throw at("expected name = value: the name before = is missing");
            if (name.size() >= 2 && (name.front() == '"' || name.front() == '\'') && name.back() == name.front())
                name = name.substr(1, name.size() - 2);
            const std::string value = t.substr(equals + 1);
            open_brackets = std::max(0, int(std::count(value.begin(), value.end(), '[')) -
                                            int(std::count(value.begin(), value.end(), ']')));
            array_start = number;
            lines_[section.empty() ? name : section + "." + name].push_back(number);
        }
        if (open_brackets > 0)
            throw CLI::ConversionError("scene file line " + std::to_string(array_start) +
                                       ": the value's [ is never closed by ]");
    }

    mutable std::map<std::string, std::vector<int>> lines_;
};

/// CLI11 reads an integer as a C literal (010 is 8, 0x20 is 32, 08 is refused) and lets a number
/// past 64 bits saturate: an integer flag takes decimal digits alone (leading zeros dropped, an
/// optional sign; no sign for an unsigned one), within 64 bits, which the value's own type then
/// narrows further. Run before the flag's other checks (a transform goes first).
inline CLI::Validator decimal_integer(bool is_unsigned) {
    return CLI::Validator(
        [is_unsigned](std::string& value) -> std::string {
            std::string_view digits = value;
            const bool negative = !digits.empty() && digits.front() == '-';
            if (!digits.empty() && (digits.front() == '+' || digits.front() == '-')) digits.remove_prefix(1);
            if (digits.empty() ||
                !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
                return "'" + value + "' is not a decimal integer";
            if (negative && is_unsigned) return "'" + value + "' is negative; a count is 0 or more";
            digits.remove_prefix(std::min(digits.find_first_not_of('0'), digits.size() - 1));
            const std::string_view limit = is_unsigned ? "18446744073709551615"
                                           : negative  ? "9223372036854775808"
                                                       : "9223372036854775807";
            if (digits.size() > limit.size() || (digits.size() == limit.size() && digits > limit))
                return value + " is beyond a 64-bit integer's range";
            value = (negative ? "-" : "") + std::string(digits);
            return {};
        },
        "", "DECIMAL");
}

/// Every integer flag of the app, its option groups' and subcommands', reads decimal_integer.
inline void read_integers_as_decimal(CLI::App& app) {
    for (CLI::Option* option : app.get_options()) {
        const std::string type = option->get_type_name();
        if (type == "INT" || type == "UINT") option->transform(decimal_integer(type == "UINT"));
    }
    for (CLI::App* group : app.get_subcommands([](const CLI::App*) { return true; })) read_integers_as_decimal(*group);
}

/// Whether `path` names a device or pipe (/dev/null, a fifo): a text output written there in place.
inline bool is_device(const std::string& path) {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    return std::filesystem::exists(status) && !std::filesystem::is_regular_file(status) &&
           !std::filesystem::is_directory(status);
}

/// A text output (a table, a CSV) checked before the work, as an output set checks a file (its
/// folder, a directory in its place, write protection, its name's length); "" and "-" (stdout)
/// and devices pass. Throws std::invalid_argument starting with the flag.
inline void require_text_output(const std::string& flag, const std::string& path) {
    if (path.empty() || path == "-" || is_device(path)) return;
    if (const std::string problem = io::output_problem(path); !problem.empty())
        throw std::invalid_argument(flag + " " + problem);
}

/// Writes a text output whole: "-" to stdout, a device in place, a file atomically (whole or not at
/// all). A failed write (a full disk) throws std::runtime_error with the system's reason.
inline void write_text(const std::string& path, const std::string& text) {
    auto write_to = [&](const std::string& file, const std::string& name) {
        std::FILE* out = file == "-" ? stdout : std::fopen(file.c_str(), "wb");
        if (!out) throw std::runtime_error(name + ": cannot write: " + std::strerror(errno));
        const bool written = std::fwrite(text.data(), 1, text.size(), out) == text.size() && std::fflush(out) == 0;
        const int error = errno;
        const bool closed = out == stdout || std::fclose(out) == 0;
        if (!written || !closed)
            throw std::runtime_error(name + ": cannot write: " + std::strerror(written ? errno : error));
    };
    if (path == "-" || is_device(path)) return write_to(path, path);
    io::write_atomically(path, [&](const std::string& temporary) { write_to(temporary, path); });
}

/// Parses the flags. Returns the exit status when the tool should stop now (help: 0, bad flags: 2);
/// what is wrong goes to `err`.
inline std::optional<int> parse(CLI::App& app, int argc, char** argv, std::ostream& err = std::cerr) {
    read_integers_as_decimal(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e, std::cout, err);
    } catch (const CLI::ConfigError& e) {
        // CLI11 reports a scene-file name that is no setting as "INI was not able to parse <name>".
        constexpr std::string_view extras = "INI was not able to parse ";
        const std::string what = e.what();
        const auto scene = std::dynamic_pointer_cast<SceneFileFormat>(app.get_config_formatter());
        if (scene && what.starts_with(extras)) {
            std::string name = what.substr(extras.size());
            if (name.ends_with(".++")) {
                name.resize(name.size() - 3);
                app.exit(CLI::ConversionError("the scene file has a section [" + name +
                                              "]; its settings are not grouped in sections"),
                         std::cout, err);
            } else {
                app.exit(CLI::ConversionError("the scene file sets " + name + scene->lines(name) +
                                              ", which is no setting of this tool (--help lists them)"),
                         std::cout, err);
            }
        } else {
            app.exit(e, std::cout, err);
        }
        return 2;
    } catch (const CLI::ParseError& e) {
        app.exit(e, std::cout, err);
        return 2;
    }
    return std::nullopt;
}

/// What a tool says of a failure, and its exit status: 2 for an invalid parameter and for memory
/// that runs out past the estimate, 1 for any other (no GL, a shader the driver rejects); none for
/// what is no std::exception.
struct Failure {
    int status = 1;
    std::string message;
    bool out_of_memory = false;
};
inline std::optional<Failure> failure_of(const std::exception_ptr& e) {
    try {
        std::rethrow_exception(e);
    } catch (const std::bad_alloc&) {
        return Failure{2, out_of_memory_message(), true};
    } catch (const std::invalid_argument& failure) {
        return Failure{2, failure.what()};
    } catch (const std::exception& failure) {
        return Failure{1, failure.what()};
    } catch (...) {
        return std::nullopt;
    }
}

/// Runs the tool's body; a failure is printed as "<tool>: error: ..." with failure_of's status.
template <class Body>
int run(std::string_view name, Body&& body) {
    // Memory that runs out inside a parallel region cannot be caught there: std::terminate, where
    // it is said as run() says it (the sizes, status 2) instead of a bare abort.
    static std::string tool_name;
    tool_name = name;
    std::set_terminate([] {
        if (const std::exception_ptr e = std::current_exception())
            if (const std::optional<Failure> failure = failure_of(e)) {
                std::fprintf(stderr, "%s: error: %s\n", tool_name.c_str(), failure->message.c_str());
                std::fflush(stderr);
                if (failure->out_of_memory) std::_Exit(2);
            }
        std::abort();
    });
    try {
        return body();
    } catch (const std::exception&) {
        const Failure failure = *failure_of(std::current_exception());
        std::fprintf(stderr, "%.*s: error: %s\n", static_cast<int>(name.size()), name.data(), failure.message.c_str());
        return failure.status;
    }
}

}  // namespace lbl::tool
