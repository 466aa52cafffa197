// A small command-line parser shared by the services and the launcher: --name value and
// --flag options, each with a help line, so that every executable has a true --help.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace vsearch::core {

class CliError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Cli {
 public:
  Cli(std::string program, std::string summary);
  // An option taking a value, with its default ("" = none).
  Cli& option(const std::string& name, const std::string& default_value, const std::string& help);
  Cli& flag(const std::string& name, const std::string& help);
  // Parses argv[first..]; throws CliError naming an unknown option or a missing value.
  void parse(int argc, char** argv, int first = 1);
  bool help_requested() const { return help_; }
  std::string help() const;

  std::string get(const std::string& name) const;
  int get_int(const std::string& name) const;
  double get_double(const std::string& name) const;
  bool has(const std::string& name) const;  // a flag was given, or an option has a value
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  struct Opt {
    std::string value;
    std::string help;
    bool is_flag = false;
    bool set = false;
  };
  std::string program_, summary_;
  std::vector<std::string> order_;
  std::map<std::string, Opt> opts_;
  std::vector<std::string> positional_;
  bool help_ = false;
};

// "1,2.5,-3" -> {1, 2.5, -3}; throws CliError naming `what` on an entry that is not a finite number.
std::vector<double> parse_doubles(const std::string& list, const std::string& what);

// --secure DIR, the same in every service and the launcher: DDS security with the material
// tools/security/make_pki.sh made in DIR. add_secure_option declares it; apply_secure_option
// exports it as $VSEARCH_SECURITY_DIR (absolute; the bus reads it, child processes inherit it).
Cli& add_secure_option(Cli& cli);
void apply_secure_option(const Cli& cli);

}  // namespace vsearch::core
