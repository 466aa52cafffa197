// Cli (see cli.hpp).
#include "vsearch/core/cli.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

namespace vsearch::core {

Cli::Cli(std::string program, std::string summary) : program_(std::move(program)), summary_(std::move(summary)) {}

Cli& Cli::option(const std::string& name, const std::string& default_value, const std::string& help) {
  order_.push_back(name);
  opts_[name] = Opt{default_value, help, false, false};
  return *this;
}

Cli& Cli::flag(const std::string& name, const std::string& help) {
  order_.push_back(name);
  opts_[name] = Opt{"", help, true, false};
  return *this;
}

void Cli::parse(int argc, char** argv, int first) {
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      help_ = true;
      continue;
    }
    if (a.rfind("--", 0) != 0) {
      positional_.push_back(a);
      continue;
    }
    std::string name = a.substr(2), value;
    const bool inline_value = name.find('=') != std::string::npos;
    if (inline_value) {
      value = name.substr(name.find('=') + 1);
      name = name.substr(0, name.find('='));
    }
    auto it = opts_.find(name);
    if (it == opts_.end()) throw CliError(program_ + ": unknown option --" + name + " (see --help)");
    if (it->second.is_flag) {
      if (inline_value) throw CliError(program_ + ": --" + name + " takes no value");
      it->second.set = true;
      continue;
    }
    if (!inline_value) {
      if (i + 1 >= argc) throw CliError(program_ + ": --" + name + " needs a value");
      value = argv[++i];
    }
    it->second.value = value;
    it->second.set = true;
  }
}

std::string Cli::help() const {
  std::ostringstream s;
  s << "usage: " << program_ << " [options]\n" << summary_ << "\n\noptions:\n";
  for (const auto& name : order_) {
    const Opt& o = opts_.at(name);
    std::string left = "  --" + name + (o.is_flag ? "" : " VALUE");
    s << left;
    for (std::size_t i = left.size(); i < 26; ++i) s << ' ';
    s << o.help;
    if (!o.is_flag && !o.value.empty()) s << " (default: " << o.value << ")";
    s << "\n";
  }
  s << "  --help                  this text\n";
  return s.str();
}

std::string Cli::get(const std::string& name) const {
  auto it = opts_.find(name);
  if (it == opts_.end()) throw CliError(program_ + ": no option --" + name);
  return it->second.value;
}

int Cli::get_int(const std::string& name) const {
  const std::string v = get(name);
  try {
    std::size_t used = 0;
    const int x = std::stoi(v, &used);
    if (used != v.size()) throw std::invalid_argument(v);
    return x;
  } catch (const std::exception&) {
    throw CliError(program_ + ": --" + name + " = '" + v + "' is not an integer");
  }
}

double Cli::get_double(const std::string& name) const {
  const std::string v = get(name);
  try {
    std::size_t used = 0;
    const double x = std::stod(v, &used);
    if (used != v.size() || !std::isfinite(x)) throw std::invalid_argument(v);
    return x;
  } catch (const std::exception&) {
    throw CliError(program_ + ": --" + name + " = '" + v + "' is not a finite number");
  }
}

bool Cli::has(const std::string& name) const {
  auto it = opts_.find(name);
  return it != opts_.end() && (it->second.set || (!it->second.is_flag && !it->second.value.empty()));
}

std::vector<double> parse_doubles(const std::string& list, const std::string& what) {
  std::vector<double> out;
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    const std::string item = list.substr(start, comma - start);
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || !std::isfinite(v))
      throw CliError(what + ": '" + item + "' is not a number (in '" + list + "')");
    out.push_back(v);
    start = comma + 1;
  }
  return out;
}

Cli& add_secure_option(Cli& cli) {
  return cli.option("secure", "", "DDS security: the directory tools/security/make_pki.sh made (or $VSEARCH_SECURITY_DIR)");
}

void apply_secure_option(const Cli& cli) {
  if (!cli.has("secure")) return;
  const auto dir = std::filesystem::absolute(cli.get("secure"));
  if (!std::filesystem::is_directory(dir)) throw CliError("--secure: '" + dir.string() + "' is not a directory");
  ::setenv("VSEARCH_SECURITY_DIR", dir.c_str(), 1);
}

}  // namespace vsearch::core
