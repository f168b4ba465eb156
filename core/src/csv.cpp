#include <spacearm/csv.hpp>
#include <spacearm/scenario.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace spacearm {

std::vector<std::vector<double>> readNumericCsv(const std::string& path, int columns, std::vector<std::string>& header) {
  std::ifstream f(path);
  if (!f) throw InputError(path + ": cannot open the file");
  std::vector<std::vector<double>> rows;
  std::string line;
  int lineno = 0;
  while (std::getline(f, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    std::vector<double> row;
    bool numeric = true;
    for (const auto& cell : cells) {
      char* end = nullptr;
      const double x = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || *end) { numeric = false; break; }
      row.push_back(x);
    }
    if (!numeric && lineno == 1 && rows.empty()) { header = cells; continue; }
    if (!numeric) throw InputError(path + ":" + std::to_string(lineno) + ": expected numbers");
    if (static_cast<int>(row.size()) != columns)
      throw InputError(path + ":" + std::to_string(lineno) + ": expected " + std::to_string(columns) + " columns, got " +
                       std::to_string(row.size()));
    rows.push_back(row);
  }
  return rows;
}

}  // namespace spacearm
