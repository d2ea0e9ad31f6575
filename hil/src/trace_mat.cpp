// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/trace_mat.h"

#include <matio.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/errors.h"
#include "hehpa/hil/output_files.h"
#include "hehpa/hil/trace_file.h"

namespace hehpa::hil {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kBufferRows = 4096;

// A char row vector (text kept alive by the caller until it is written).
matvar_t* CharVariable(const char* name, const std::string& text) {
  std::size_t dims[2] = {1, text.size()};
  return Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UTF8, 2, dims, const_cast<char*>(text.data()), MAT_F_DONT_COPY_DATA);
}

// A 1x1 struct `name` with a char field per column: units.x_P = 'm'. Null when matio fails. The
// struct owns its fields; their text stays in `texts` until the struct is written.
matvar_t* TextStruct(const char* name, const std::vector<const char*>& fields, const std::vector<std::string>& texts) {
  std::size_t one[2] = {1, 1};
  matvar_t* variable = Mat_VarCreateStruct2(name, 2, one, fields.data());
  for (std::size_t c = 0; c < texts.size() && variable != nullptr; ++c) {
    matvar_t* text = CharVariable(nullptr, texts[c]);
    if (text == nullptr) {
      Mat_VarFree(variable);
      return nullptr;
    }
    Mat_VarSetStructFieldByName(variable, fields[c], 0, text);  // a field of ours: none before
  }
  return variable;
}

bool WriteVariable(mat_t* mat, matvar_t* variable) {
  const bool ok = variable != nullptr && Mat_VarWrite(mat, variable, MAT_COMPRESSION_ZLIB) == 0;
  Mat_VarFree(variable);
  return ok;
}

class MatTraceFile final : public TraceFile {
 public:
  MatTraceFile(const std::string& dir, const TraceFileSetup& setup)
      : path_(dir + "/" + TraceFileName("mat")),
        partial_(path_ + ".partial"),
        columns_dir_(path_ + ".columns"),
        columns_(setup.columns),
        metadata_(setup.metadata_json) {
    std::error_code error;
    fs::remove_all(columns_dir_, error);
    if (!fs::create_directories(columns_dir_, error) || error) {
      throw emulator::ConfigError("cannot create '" + columns_dir_ + "': " + error.message());
    }
    for (const TraceColumn* c : columns_) {
      std::FILE* file = std::fopen((columns_dir_ + "/" + c->name).c_str(), "wb");
      if (file == nullptr) {
        const std::string why = std::strerror(errno);
        CloseColumnFiles();
        throw emulator::ConfigError("cannot create '" + columns_dir_ + "/" + c->name + "': " + why);
      }
      files_.push_back(file);
    }
    buffers_.assign(columns_.size(), {});
    for (auto& b : buffers_) b.reserve(kBufferRows);
  }

  ~MatTraceFile() override {
    CloseColumnFiles();
    std::error_code error;
    fs::remove_all(columns_dir_, error);
  }
  MatTraceFile(const MatTraceFile&) = delete;
  MatTraceFile& operator=(const MatTraceFile&) = delete;

  void Append(const TraceRow& row) override {
    for (std::size_t c = 0; c < columns_.size(); ++c) buffers_[c].push_back(columns_[c]->value(row));
    ++rows_;
    if (buffers_.front().size() >= kBufferRows) FlushBuffers();
  }

  void Close(const std::string& summary_json) override {
    FlushBuffers();
    if (!CloseColumnFiles() || failed_) {
      throw emulator::SetupError("writing '" + columns_dir_ + "' failed: " + std::strerror(errno));
    }
    mat_t* mat = Mat_CreateVer(partial_.c_str(), "HEHPA-HIL trace", MAT_FT_MAT5);
    if (mat == nullptr) throw emulator::SetupError("cannot create '" + partial_ + "' (matio)");
    nlohmann::json names = nlohmann::json::array();
    std::vector<const char*> fields;
    for (const TraceColumn* c : columns_) {
      names.push_back(c->name);
      fields.push_back(c->name.c_str());
    }
    fields.push_back(nullptr);
    bool ok = true;
    std::vector<double> column(rows_);
    for (std::size_t c = 0; c < columns_.size() && ok; ++c) {
      const std::string file_name = columns_dir_ + "/" + columns_[c]->name;
      std::FILE* file = std::fopen(file_name.c_str(), "rb");
      ok = file != nullptr && std::fread(column.data(), sizeof(double), rows_, file) == rows_;
      if (file != nullptr) std::fclose(file);
      std::size_t dims[2] = {rows_, 1};
      ok = ok && WriteVariable(mat, Mat_VarCreate(columns_[c]->name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                                                  column.data(), MAT_F_DONT_COPY_DATA));
    }
    std::vector<std::string> units, descriptions;
    for (const TraceColumn* c : columns_) {
      units.emplace_back(c->unit);
      descriptions.push_back(c->description);
    }
    ok = ok && WriteVariable(mat, TextStruct("units", fields, units)) &&
         WriteVariable(mat, TextStruct("descriptions", fields, descriptions));
    const std::string columns_text = names.dump();
    ok = ok && WriteVariable(mat, CharVariable("columns", columns_text)) &&
         WriteVariable(mat, CharVariable("metadata", metadata_)) &&
         WriteVariable(mat, CharVariable("summary", summary_json));
    const bool closed = Mat_Close(mat) == 0;
    if (!ok || !closed) throw emulator::SetupError("writing '" + partial_ + "' failed (matio; a full disk?)");
    RenameIntoPlace(partial_, path_);
    std::error_code error;
    fs::remove_all(columns_dir_, error);
  }

  const std::string& path() const override { return path_; }

 private:
  // A column's rows go out 4096 at a time: one write per column, not one per value.
  void FlushBuffers() {
    for (std::size_t c = 0; c < files_.size(); ++c) {
      if (std::fwrite(buffers_[c].data(), sizeof(double), buffers_[c].size(), files_[c]) != buffers_[c].size()) {
        failed_ = true;
      }
      buffers_[c].clear();
    }
  }

  bool CloseColumnFiles() {
    bool ok = true;
    for (std::FILE* f : files_) ok = std::fclose(f) == 0 && ok;
    files_.clear();
    return ok;
  }

  std::string path_, partial_, columns_dir_;
  std::vector<const TraceColumn*> columns_;
  std::string metadata_;
  std::vector<std::FILE*> files_;
  std::vector<std::vector<double>> buffers_;
  std::size_t rows_ = 0;
  bool failed_ = false;
};

}  // namespace

void RegisterMatTraceFormat() {
  RegisterTraceFormat("mat", [](const std::string& dir, const TraceFileSetup& setup) -> std::unique_ptr<TraceFile> {
    return std::make_unique<MatTraceFile>(dir, setup);
  });
}

}  // namespace hehpa::hil
