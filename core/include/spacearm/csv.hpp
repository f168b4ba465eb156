#pragma once
/// Numeric CSV files a user writes by hand (the states of `spacearm-cli model`).
#include <string>
#include <vector>

namespace spacearm {

/// The rows of a CSV file of numbers, each with `columns` cells; a first line that is not
/// numeric is the header. Throws InputError naming the file and line of a bad row.
std::vector<std::vector<double>> readNumericCsv(const std::string& path, int columns, std::vector<std::string>& header);

}  // namespace spacearm
