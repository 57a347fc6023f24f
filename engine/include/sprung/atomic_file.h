// Atomic file writing: a reader never sees a half-written file.
#pragma once

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string_view>

namespace sprung {

/// Creates the folders above `path` (nothing if it has none). Throws
/// InputError naming the folder when one cannot be created.
void CreateParentFolders(const std::filesystem::path& path);

/// Writes `content` to `path` atomically: the data goes to `path.tmp.<pid>`,
/// is flushed and fsync'ed, then renamed over `path`. Creates parent folders.
/// Throws InputError if the folder cannot be created or the file written.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view content);

/// Same, with a callback that streams into the temporary file.
void WriteFileAtomic(const std::filesystem::path& path,
                     const std::function<void(std::ostream&)>& writer);

/// Copies the file `from` to `to` atomically, as WriteFileAtomic (the copy
/// is made by the kernel: std::filesystem::copy_file). Throws InputError
/// naming `from` if it cannot be read, `to` if it cannot be written.
void CopyFileAtomic(const std::filesystem::path& from, const std::filesystem::path& to);

}  // namespace sprung
