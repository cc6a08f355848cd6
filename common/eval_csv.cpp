// eval_csv.cpp — eval.csv rows and the shared CSV file helpers (append with header, truncate after a resume).
#include "common/eval_csv.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace rcac {

FILE* open_append(const std::string& path, const std::string& header) {
  const bool fresh = !std::filesystem::exists(path) || std::filesystem::file_size(path) == 0;
  FILE* f = std::fopen(path.c_str(), "a");
  if (!f) throw std::runtime_error("cannot open " + path + " for writing");
  if (fresh) {
    std::fputs(header.c_str(), f);
    std::fflush(f);
  }
  return f;
}

double EvalRow::mean() const {
  double s = 0;
  for (double r : returns) s += r;
  return returns.empty() ? 0 : s / static_cast<double>(returns.size());
}
double EvalRow::std() const {
  const double m = mean();
  double s = 0;
  for (double r : returns) s += (r - m) * (r - m);
  return returns.empty() ? 0 : std::sqrt(s / static_cast<double>(returns.size()));
}
double EvalRow::min() const { return returns.empty() ? 0 : *std::min_element(returns.begin(), returns.end()); }
double EvalRow::max() const { return returns.empty() ? 0 : *std::max_element(returns.begin(), returns.end()); }

EvalCsv::EvalCsv(const std::string& path, int episodes) : episodes_(episodes) {
  std::string h = "env_steps,agent_steps,updates,mean,std,min,max";
  for (int i = 0; i < episodes; ++i) h += ",return_" + std::to_string(i);
  f_ = open_append(path, h + "\n");
}
EvalCsv::~EvalCsv() {
  if (f_) std::fclose(f_);
}

void EvalCsv::add(const EvalRow& r) {
  std::fprintf(f_, "%lld,%lld,%lld,%.6f,%.6f,%.6f,%.6f", static_cast<long long>(r.env_steps),
               static_cast<long long>(r.agent_steps), static_cast<long long>(r.updates), r.mean(), r.std(), r.min(),
               r.max());
  for (int i = 0; i < episodes_; ++i)
    std::fprintf(f_, ",%.6f", i < static_cast<int>(r.returns.size()) ? r.returns[i] : std::nan(""));
  std::fputc('\n', f_);
  std::fflush(f_);
}

void truncate_csv(const std::string& path, int column, int64_t keep_through) {
  if (!std::filesystem::exists(path)) return;
  std::ifstream in(path);
  std::string line, out;
  bool first = true;
  while (std::getline(in, line)) {
    if (first) {
      out += line + "\n", first = false;
      continue;
    }
    std::stringstream ss(line);
    std::string cell;
    for (int c = 0; c <= column && std::getline(ss, cell, ','); ++c) {
    }
    try {
      if (std::stoll(cell) <= keep_through) out += line + "\n";
    } catch (const std::exception&) {
      // a torn last line from a crash: dropped
    }
  }
  in.close();
  const std::string tmp = path + ".tmp";
  {
    std::ofstream o(tmp, std::ios::trunc);
    o << out;
  }
  std::filesystem::rename(tmp, path);
}

int64_t last_csv_value(const std::string& path, int column, int64_t fallback) {
  std::ifstream in(path);
  std::string line;
  int64_t v = fallback;
  bool first = true;
  while (std::getline(in, line)) {
    if (first) {
      first = false;
      continue;
    }
    std::stringstream ss(line);
    std::string cell;
    for (int c = 0; c <= column && std::getline(ss, cell, ','); ++c) {
    }
    try {
      v = std::stoll(cell);
    } catch (const std::exception&) {
    }
  }
  return v;
}

std::vector<std::pair<std::string, double>> last_csv_row(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> names;
  std::vector<std::pair<std::string, double>> last;
  auto split = [](const std::string& l) {
    std::vector<std::string> cells;
    std::stringstream ss(l);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    return cells;
  };
  if (!std::getline(in, line)) return last;
  names = split(line);
  while (std::getline(in, line)) {
    const auto cells = split(line);
    if (cells.size() != names.size()) continue;  // a torn line
    std::vector<std::pair<std::string, double>> row;
    try {
      for (size_t i = 0; i < cells.size(); ++i) row.emplace_back(names[i], std::stod(cells[i]));
    } catch (const std::exception&) {
      continue;
    }
    last = std::move(row);
  }
  return last;
}

}  // namespace rcac
