// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/trace_hdf5.h"

#include <hdf5.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/errors.h"
#include "hehpa/hil/output_files.h"
#include "hehpa/hil/trace_file.h"

namespace hehpa::hil {
namespace {

constexpr hsize_t kChunkRows = 4096;
constexpr int kDeflateLevel = 1;

// A variable-length UTF-8 string attribute (h5py reads it as str, MATLAB's h5readatt as char).
bool WriteStringAttribute(hid_t object, const char* name, const std::string& text) {
  const hid_t type = H5Tcopy(H5T_C_S1);
  const hid_t space = H5Screate(H5S_SCALAR);
  bool ok = type >= 0 && space >= 0 && H5Tset_size(type, H5T_VARIABLE) >= 0 && H5Tset_cset(type, H5T_CSET_UTF8) >= 0;
  if (ok) {
    const hid_t attribute = H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    const char* data = text.c_str();
    ok = attribute >= 0 && H5Awrite(attribute, type, &data) >= 0;
    if (attribute >= 0) ok = H5Aclose(attribute) >= 0 && ok;
  }
  if (space >= 0) H5Sclose(space);
  if (type >= 0) H5Tclose(type);
  return ok;
}

class Hdf5TraceFile final : public TraceFile {
 public:
  Hdf5TraceFile(const std::string& dir, const TraceFileSetup& setup)
      : path_(dir + "/" + TraceFileName("hdf5")),
        partial_(path_ + ".partial"),
        columns_(setup.columns),
        flush_interval_(std::chrono::duration<double>(setup.flush_interval_s)) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // a failure is reported here, with the file's name
    const hid_t access = H5Pcreate(H5P_FILE_ACCESS);
    // The latest format: what single-writer/multiple-reader mode needs, and attributes past 64 KiB.
    if (access < 0 || H5Pset_libver_bounds(access, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST) < 0) {
      if (access >= 0) H5Pclose(access);
      throw emulator::SetupError("HDF5: cannot set up a file access property list");
    }
    file_ = H5Fcreate(partial_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access);
    H5Pclose(access);
    if (file_ < 0) throw emulator::ConfigError("cannot create '" + partial_ + "' (HDF5)");
    nlohmann::json names = nlohmann::json::array();
    for (const TraceColumn* c : columns_) names.push_back(c->name);
    bool ok = WriteStringAttribute(file_, "columns", names.dump()) &&
              WriteStringAttribute(file_, "metadata", setup.metadata_json);
    for (const TraceColumn* c : columns_) {
      hsize_t size = 0, max_size = H5S_UNLIMITED, chunk = kChunkRows;
      const hid_t space = H5Screate_simple(1, &size, &max_size);
      const hid_t create = H5Pcreate(H5P_DATASET_CREATE);
      ok = ok && space >= 0 && create >= 0 && H5Pset_chunk(create, 1, &chunk) >= 0 && H5Pset_shuffle(create) >= 0 &&
           H5Pset_deflate(create, kDeflateLevel) >= 0;
      const hid_t dataset =
          ok ? H5Dcreate2(file_, c->name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, create, H5P_DEFAULT) : -1;
      if (create >= 0) H5Pclose(create);
      if (space >= 0) H5Sclose(space);
      ok = ok && dataset >= 0 && WriteStringAttribute(dataset, "unit", c->unit) &&
           WriteStringAttribute(dataset, "description", c->description);
      datasets_.push_back(dataset);
    }
    ok = ok && H5Fstart_swmr_write(file_) >= 0;
    if (!ok) {
      CloseHandles();
      std::remove(partial_.c_str());
      throw emulator::SetupError("HDF5: cannot set up the datasets of '" + partial_ + "'");
    }
    buffers_.assign(columns_.size(), {});
    for (auto& b : buffers_) b.reserve(kChunkRows);
    last_flush_ = std::chrono::steady_clock::now();
  }

  ~Hdf5TraceFile() override {
    if (file_ < 0) return;
    Flush();
    CloseHandles();
    if (rows_ == 0) std::remove(partial_.c_str());  // else left, readable, for a person to look at
  }
  Hdf5TraceFile(const Hdf5TraceFile&) = delete;
  Hdf5TraceFile& operator=(const Hdf5TraceFile&) = delete;

  void Append(const TraceRow& row) override {
    for (std::size_t c = 0; c < columns_.size(); ++c) buffers_[c].push_back(columns_[c]->value(row));
    // The clock is read every 64 rows: a flush at least once a second costs no clock read per row.
    if (buffers_.front().size() >= kChunkRows ||
        ((buffers_.front().size() & 63) == 0 && std::chrono::steady_clock::now() - last_flush_ >= flush_interval_)) {
      Flush();
    }
  }

  void Close(const std::string& summary_json) override {
    if (file_ < 0) return;
    Flush();
    const bool closed = CloseHandles();
    if (failed_ || !closed) throw emulator::SetupError("writing '" + partial_ + "' failed (HDF5): " + failure_);
    // The summary comes when the run has ended: added outside single-writer mode, which adds no
    // attribute.
    const hid_t access = H5Pcreate(H5P_FILE_ACCESS);
    bool ok = access >= 0 && H5Pset_libver_bounds(access, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST) >= 0;
    const hid_t file = ok ? H5Fopen(partial_.c_str(), H5F_ACC_RDWR, access) : -1;
    if (access >= 0) H5Pclose(access);
    ok = file >= 0 && WriteStringAttribute(file, "summary", summary_json);
    if (file >= 0) ok = H5Fclose(file) >= 0 && ok;
    if (!ok) throw emulator::SetupError("writing the summary into '" + partial_ + "' failed (HDF5)");
    RenameIntoPlace(partial_, path_);
  }

  const std::string& path() const override { return path_; }

 private:
  void Flush() {
    last_flush_ = std::chrono::steady_clock::now();
    const hsize_t n = buffers_.empty() ? 0 : buffers_.front().size();
    if (n == 0 || failed_) {
      for (auto& b : buffers_) b.clear();
      return;
    }
    for (std::size_t c = 0; c < datasets_.size() && !failed_; ++c) {
      const hsize_t size = rows_ + n, start = rows_, count = n;
      bool ok = H5Dset_extent(datasets_[c], &size) >= 0;
      const hid_t file_space = ok ? H5Dget_space(datasets_[c]) : -1;
      const hid_t memory_space = H5Screate_simple(1, &count, nullptr);
      ok = ok && file_space >= 0 && memory_space >= 0 &&
           H5Sselect_hyperslab(file_space, H5S_SELECT_SET, &start, nullptr, &count, nullptr) >= 0 &&
           H5Dwrite(datasets_[c], H5T_NATIVE_DOUBLE, memory_space, file_space, H5P_DEFAULT, buffers_[c].data()) >= 0 &&
           H5Dflush(datasets_[c]) >= 0;  // what single-writer mode makes visible, and what a kill keeps
      if (memory_space >= 0) H5Sclose(memory_space);
      if (file_space >= 0) H5Sclose(file_space);
      if (!ok) {
        failed_ = true;
        failure_ = "column " + columns_[c]->name + " at row " + std::to_string(rows_) + " (a full disk?)";
      }
    }
    if (!failed_) rows_ += n;
    for (auto& b : buffers_) b.clear();
  }

  bool CloseHandles() {
    bool ok = true;
    for (const hid_t d : datasets_) ok = (d < 0 || H5Dclose(d) >= 0) && ok;
    datasets_.clear();
    if (file_ >= 0) ok = H5Fclose(file_) >= 0 && ok;
    file_ = -1;
    return ok;
  }

  std::string path_, partial_;
  std::vector<const TraceColumn*> columns_;
  std::chrono::duration<double> flush_interval_;
  hid_t file_ = -1;
  std::vector<hid_t> datasets_;
  std::vector<std::vector<double>> buffers_;
  hsize_t rows_ = 0;
  std::chrono::steady_clock::time_point last_flush_;
  bool failed_ = false;
  std::string failure_;
};

}  // namespace

void RegisterHdf5TraceFormat() {
  RegisterTraceFormat("hdf5", [](const std::string& dir, const TraceFileSetup& setup) -> std::unique_ptr<TraceFile> {
    return std::make_unique<Hdf5TraceFile>(dir, setup);
  });
}

}  // namespace hehpa::hil
