// A SimFlash (the F4's flash rules) whose content lives in a file: `joint_sil --param-store FILE`.
// The file is the sectors' bytes back to back, nothing else. Every erase and program is written
// through at once, so a SIL killed in the middle of a store leaves the file as a power cut leaves
// a flash (the store's commit protocol then picks the older record). A missing file is an erased
// flash, created at the first erase; a file of the wrong size is refused at open() with a message.
// Host only, header only.
#pragma once

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "hal/flash.hpp"
#include "sim_hal/sim_flash.hpp"

namespace tjc::sim {

class FileFlash {
 public:
  // Two 16 KiB sectors (the F405's smallest): banks A and B of the SIL's parameter store.
  static std::vector<uint32_t> sil_sectors() { return {16384, 16384}; }

  struct OpenResult {
    std::unique_ptr<FileFlash> flash;  // null on error
    std::string error;
    explicit operator bool() const { return flash != nullptr; }
  };

  static OpenResult open(const std::string& path,
                         std::vector<uint32_t> sector_sizes = sil_sectors()) {
    OpenResult r;
    std::unique_ptr<FileFlash> f(new FileFlash(path, std::move(sector_sizes)));
    uint32_t total = 0;
    for (uint32_t s = 0; s < f->sim_.sector_count(); ++s) total += f->sim_.sector_size(s);
    std::FILE* in = std::fopen(path.c_str(), "rb");
    if (in == nullptr) {
      if (errno != ENOENT) {
        r.error = "param store " + path + ": " + std::strerror(errno);
        return r;
      }
      r.flash = std::move(f);  // no file yet: erased, no record
      return r;
    }
    std::vector<uint8_t> bytes(total + 1u);
    const std::size_t n = std::fread(bytes.data(), 1, bytes.size(), in);
    const bool read_error = std::ferror(in) != 0;
    std::fclose(in);
    if (read_error) {
      r.error = "param store " + path + ": read error";
      return r;
    }
    if (n != total) {
      r.error = "param store " + path + ": " + (n > total ? "more than " : "") +
                std::to_string(n > total ? total : n) + " bytes, expected " +
                std::to_string(total) + " (the image of " + std::to_string(f->sim_.sector_count()) +
                " flash sectors): not a joint_sil parameter file (remove it to start from the "
                "defaults)";
      return r;
    }
    std::size_t at = 0;
    for (uint32_t s = 0; s < f->sim_.sector_count(); ++s) {
      const std::span<uint8_t> sector = f->sim_.raw(s);
      std::memcpy(sector.data(), bytes.data() + at, sector.size());
      at += sector.size();
    }
    f->exists_ = true;
    r.flash = std::move(f);
    return r;
  }

  FileFlash(const FileFlash&) = delete;
  FileFlash& operator=(const FileFlash&) = delete;

  // ---- hal::SectorFlash ------------------------------------------------------------------------
  uint32_t sector_count() const { return sim_.sector_count(); }
  uint32_t sector_size(uint32_t sector) const { return sim_.sector_size(sector); }
  hal::FlashStatus erase_sector(uint32_t sector) {
    const hal::FlashStatus s = sim_.erase_sector(sector);
    if (s != hal::FlashStatus::ok) return s;
    return write_through(sector, 0, sim_.sector_size(sector));
  }
  hal::FlashStatus program_word(uint32_t sector, uint32_t offset, uint32_t word) {
    const hal::FlashStatus s = sim_.program_word(sector, offset, word);
    if (s != hal::FlashStatus::ok) return s;
    return write_through(sector, offset, hal::kFlashWordBytes);
  }
  hal::FlashStatus read(uint32_t sector, uint32_t offset, std::span<uint8_t> out) const {
    return sim_.read(sector, offset, out);
  }

  const std::string& path() const { return path_; }
  bool file_exists() const { return exists_; }

 private:
  FileFlash(std::string path, std::vector<uint32_t> sizes)
      : path_(std::move(path)), sim_(std::move(sizes)) {}

  uint64_t base_of(uint32_t sector) const {
    uint64_t b = 0;
    for (uint32_t s = 0; s < sector; ++s) b += sim_.sector_size(s);
    return b;
  }

  // The changed bytes into the file (the whole image if the file does not exist yet). A failed
  // write is the flash failing: hardware_error, and the store reports it.
  hal::FlashStatus write_through(uint32_t sector, uint32_t offset, uint32_t length) {
    std::FILE* f = std::fopen(path_.c_str(), exists_ ? "r+b" : "wb");
    if (f == nullptr) return hal::FlashStatus::hardware_error;
    bool ok = true;
    if (!exists_) {
      for (uint32_t s = 0; s < sim_.sector_count() && ok; ++s) {
        const std::span<const uint8_t> bytes = std::as_const(sim_).raw(s);
        ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
      }
    } else {
      const std::span<const uint8_t> bytes =
          std::as_const(sim_).raw(sector).subspan(offset, length);
      ok = std::fseek(f, static_cast<long>(base_of(sector) + offset), SEEK_SET) == 0 &&
           std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    }
    ok = std::fclose(f) == 0 && ok;
    if (!ok) return hal::FlashStatus::hardware_error;
    exists_ = true;
    return hal::FlashStatus::ok;
  }

  std::string path_;
  SimFlash sim_;
  bool exists_ = false;
};

static_assert(hal::SectorFlash<FileFlash>);

}  // namespace tjc::sim
