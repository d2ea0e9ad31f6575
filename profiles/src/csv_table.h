// SPDX-License-Identifier: Apache-2.0
#pragma once
// A minimal CSV reader for numeric tables with a `name[unit]` header: selects columns by header cell,
// parses every selected cell as a finite number, and names file, line, column and value on error.

#include <istream>
#include <string>
#include <vector>

namespace hehpa::profiles {

struct CsvColumns {
  std::vector<std::vector<double>> columns;  // one vector per requested header cell
  std::vector<int> line_numbers;             // source line of each row, for later error messages
};

/// Reads a table from `in` and returns the requested columns; `name` names it in errors ("CSV file
/// 'p.csv'"). Lines that are empty or start with '#' are skipped. Throws ConfigError.
CsvColumns ReadCsvColumns(std::istream& in, const std::string& name, const std::vector<std::string>& header_cells);

}  // namespace hehpa::profiles
