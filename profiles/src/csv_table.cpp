// SPDX-License-Identifier: Apache-2.0
#include "csv_table.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <string_view>

#include "hehpa/emulator/errors.h"

namespace hehpa::profiles {
namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> SplitCells(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    cells.push_back(Trim(line.substr(start, comma == std::string_view::npos ? line.npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

}  // namespace

CsvColumns ReadCsvColumns(std::istream& in, const std::string& name, const std::vector<std::string>& header_cells) {
  std::string line;
  int line_number = 0;
  std::vector<std::size_t> selected;  // index of each requested column in the file
  std::size_t cell_count = 0;
  CsvColumns result;
  result.columns.resize(header_cells.size());
  while (std::getline(in, line)) {
    ++line_number;
    const std::string_view text = Trim(line);
    if (text.empty() || text.front() == '#') continue;
    const auto cells = SplitCells(text);
    const std::string where = name + " line " + std::to_string(line_number);
    if (selected.empty()) {
      for (const auto& wanted : header_cells) {
        std::size_t index = 0;
        while (index < cells.size() && cells[index] != wanted) ++index;
        if (index == cells.size()) {
          std::string expected;
          for (const auto& h : header_cells) expected += (expected.empty() ? "" : ",") + h;
          throw emulator::ConfigError(where + ": header has no column '" + wanted + "' (expected columns " + expected +
                                      "; got '" + std::string(text) + "')");
        }
        selected.push_back(index);
      }
      cell_count = cells.size();
      continue;
    }
    if (cells.size() != cell_count) {
      throw emulator::ConfigError(where + ": has " + std::to_string(cells.size()) + " cells, the header has " +
                                  std::to_string(cell_count));
    }
    for (std::size_t c = 0; c < selected.size(); ++c) {
      const std::string_view cell = cells[selected[c]];
      double value = 0;
      const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
      if (cell.empty() || ec != std::errc() || end != cell.data() + cell.size()) {
        throw emulator::ConfigError(where + ", column '" + header_cells[c] + "': '" + std::string(cell) +
                                    "' is not a number");
      }
      if (!std::isfinite(value)) {
        throw emulator::ConfigError(where + ", column '" + header_cells[c] + "': " + std::string(cell) +
                                    " is not finite");
      }
      result.columns[c].push_back(value);
    }
    result.line_numbers.push_back(line_number);
  }
  if (in.bad()) throw emulator::ConfigError(name + ": read error: " + std::strerror(errno));
  if (selected.empty()) throw emulator::ConfigError(name + ": no header line");
  if (result.line_numbers.empty()) throw emulator::ConfigError(name + ": no data rows");
  return result;
}

}  // namespace hehpa::profiles
