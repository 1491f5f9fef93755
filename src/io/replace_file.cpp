#include "io/replace_file.h"

#include <fcntl.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>

namespace hydtune {

int ReplaceFile(const std::string& tmp, const std::string& path) {
  // Only a file (or a link) is swapped: exchanging with a folder would succeed and move it.
  struct stat st;
  if (::lstat(path.c_str(), &st) == 0 && !S_ISDIR(st.st_mode) &&
      ::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, path.c_str(), RENAME_EXCHANGE) == 0) {
    ::unlink(tmp.c_str());  // the previous output; a failure here leaves only a stray file
    return 0;
  }
  // No previous output, or no exchange here (EINVAL: file system, ENOSYS: kernel): a plain
  // rename, which also reports a folder at `path` or a permission error as before.
  if (::rename(tmp.c_str(), path.c_str()) == 0) return 0;
  return errno;
}

}  // namespace hydtune
