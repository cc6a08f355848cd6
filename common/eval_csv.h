// eval_csv.h — eval.csv (one row per evaluation: env steps, agent steps, updates, mean, std, min, max and every
// episode's return) and the CSV helpers the run directory's files share. Used by rcac-train, the evaluator process
// and the plotting tools. Rows are flushed as written; never buffers a row past add().
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

namespace rcac {

// Opens path for appending and writes `header` first when the file is new or empty. Throws if it cannot.
FILE* open_append(const std::string& path, const std::string& header);

struct EvalRow {
  int64_t env_steps = 0, agent_steps = 0, updates = 0;
  std::vector<double> returns;
  double mean() const;
  double std() const;  // population std, as numpy's np.std
  double min() const;
  double max() const;
};

class EvalCsv {
 public:
  explicit EvalCsv(const std::string& path, int episodes);
  ~EvalCsv();
  void add(const EvalRow& r);

 private:
  FILE* f_ = nullptr;
  int episodes_;
};

// Keeps the header and the rows whose integer in `column` is ≤ keep_through (a torn last line is dropped);
// rewrites the file atomically. A missing file is left missing.
void truncate_csv(const std::string& path, int column, int64_t keep_through);
// The integer in `column` of the file's last complete row; `fallback` when the file is missing or has no row.
int64_t last_csv_value(const std::string& path, int column, int64_t fallback);
// The file's last complete row as (column name, value) pairs, in the header's order; empty when the file is missing
// or has no complete row (one with as many numbers as the header has names).
std::vector<std::pair<std::string, double>> last_csv_row(const std::string& path);

}  // namespace rcac
