#pragma once
// A result folder that appears whole or not at all. Everything is written into a staging folder beside the
// final one (".NAME.staging-PID"); commit() swaps it into place: atomically (renameat2 RENAME_EXCHANGE)
// where the filesystem allows it, else by renaming the previous folder aside first. The previous folder is
// kept until the new one is in place, then removed. A run that fails, throws or is killed before commit()
// leaves the previous folder (or none) as it was; stale staging folders of dead runs are removed by the
// next run into the same place.
#include <filesystem>
#include <string>

namespace diaphragm {

class OutputFolder {
 public:
  // Creates the staging folder at once, so an --out that cannot be written (a regular file, a read-only
  // place) is found before any work: throws InputError("--out", "...") then.
  explicit OutputFolder(std::filesystem::path final_dir);
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  ~OutputFolder();  // removes the staging folder unless committed

  // The staging path of a file given relative to the folder ("fields/rd.vtu"); creates its parent folders.
  std::filesystem::path path(const std::string& relative) const;
  const std::filesystem::path& dir() const { return staging_; }  // the staging folder itself
  const std::filesystem::path& final_path() const { return final_; }
  // Move the staged folder into place. Throws std::runtime_error when that fails (nothing is lost: the
  // previous folder stays).
  void commit();

 private:
  std::filesystem::path final_, staging_;
  bool committed_ = false;
};

}  // namespace diaphragm
