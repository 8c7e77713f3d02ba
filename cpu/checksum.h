#pragma once
// CRC-32 (zlib's) of any number of bytes: zlib takes lengths of 32 bits, so longer data is fed in
// chunks of 1 GiB. Chain calls by passing the previous result as `crc` (start from 0).
#include <zlib.h>
#include <algorithm>
#include <cstddef>
#include <cstdint>

namespace sc {

inline uint32_t crc32_of(const void* data, size_t bytes, uint32_t crc = 0) {
    const auto* p = static_cast<const Bytef*>(data);
    uLong c = crc;
    for (size_t at = 0; at < bytes; at += size_t(1) << 30) c = crc32(c, p + at, uInt(std::min(bytes - at, size_t(1) << 30)));
    return uint32_t(c);
}

}  // namespace sc
