// The process's memory ceiling (issue 16, `--max-memory`): a request for memory beyond it is
// an Error with the figures ("needs 256.0 GiB ... ceiling 19.2 GiB"), which the tools turn
// into one line and exit 2, instead of the kernel's OOM killer ending the process unseen.
//
// What is counted: every block of core/uninit_vector's page allocator (allocate_pages), i.e.
// every voxel array (Volume::data) and the other big flat arrays that use it; those are
// what a file's header sizes, and most of a run's memory. Small allocations (operator new
// below 4 MiB, std::vector of other allocators) are not counted: the ceiling bounds the big
// arrays, not the resident set exactly. The default ceiling is 80% of physical memory
// (sysconf), so that one volume too large for the machine fails at once with its size.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

namespace vseg {

std::uint64_t physical_memory_bytes();         // 0 when unknown
std::uint64_t memory_ceiling();                // bytes; the default until set
void set_memory_ceiling(std::uint64_t bytes);  // 0: no ceiling
std::uint64_t memory_in_use();                 // bytes counted now (see above)

// Counts `bytes` against the ceiling, or throws Error naming the request, what is in use and
// the ceiling. release_memory gives them back. Thread-safe.
void reserve_memory(std::uint64_t bytes);
void release_memory(std::uint64_t bytes) noexcept;

// "4G", "512M", "1.5GiB", "2000000000" (bytes); K, M, G, T are powers of 1024; case-insensitive,
// an optional trailing "B" or "iB". Throws Error("<what>: ...") on anything else or on 0.
std::uint64_t parse_memory_size(const std::string& text, const std::string& what = "--max-memory");
// 1536 MiB -> "1.5 GiB".
std::string format_bytes(std::uint64_t bytes);

}  // namespace vseg
