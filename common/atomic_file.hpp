#pragma once
// Write-then-rename output: a file either appears complete or not at all, so an interrupted or failed run
// never leaves a half-written result.
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

namespace diaphragm {

// Calls write(stream) on DIR/.NAME.tmp, then renames it to path. Throws std::runtime_error naming the file
// on any I/O failure (the temporary is removed).
void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);
void write_text_atomically(const std::filesystem::path& path, const std::string& text);
// The temporary name write_file_atomically uses (for writers that need a path, e.g. cairo's PNG output).
std::filesystem::path temporary_path(const std::filesystem::path& path);
// Rename a finished temporary onto its final name (throws on failure).
void commit_temporary(const std::filesystem::path& tmp, const std::filesystem::path& path);
// A whole file's bytes into `text`; false when it cannot be opened (text untouched).
bool read_text(const std::filesystem::path& path, std::string& text);
// The same, "" when it cannot be opened (for hashing inputs already checked to exist, or a parse that then
// reports the problem).
std::string file_text(const std::filesystem::path& path);

}  // namespace diaphragm
