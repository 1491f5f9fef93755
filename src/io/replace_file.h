// Putting a finished temporary file in place of an output.
#pragma once

#include <string>

namespace hydtune {

// Moves the finished file `tmp` to `path` (same folder) so that `path` always names either the
// previous file or the new one, whole. Returns 0, or the errno of the failed step; on failure
// `path` is untouched and `tmp` is left to the caller.
//
// An existing `path` is swapped with `tmp` atomically (renameat2 RENAME_EXCHANGE) and the old
// file, now at `tmp`, is unlinked. A plain rename over an existing file makes ext4 (auto_da_alloc)
// start writing the new file back inside the rename: 1.3-1.5 ms for a 1.8 MB run CSV here, against
// 0.2 ms for the exchange and the unlink. Neither way is a durability promise (hydtune does not
// fsync its outputs, which can be regenerated). Where exchange is unsupported, a plain rename.
int ReplaceFile(const std::string& tmp, const std::string& path);

}  // namespace hydtune
