#include "core/memory.hpp"

#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "core/error.hpp"

namespace vseg {

namespace {

std::uint64_t default_ceiling() {
  const std::uint64_t phys = physical_memory_bytes();
  return phys ? std::uint64_t(0.8 * double(phys)) : 0;
}

std::atomic<std::uint64_t>& ceiling() {
  static std::atomic<std::uint64_t> c{default_ceiling()};
  return c;
}
std::atomic<std::uint64_t> in_use{0};

}  // namespace

std::uint64_t physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return 0;
  return std::uint64_t(pages) * std::uint64_t(page);
}

std::uint64_t memory_ceiling() { return ceiling().load(std::memory_order_relaxed); }
void set_memory_ceiling(std::uint64_t bytes) { ceiling().store(bytes, std::memory_order_relaxed); }
std::uint64_t memory_in_use() { return in_use.load(std::memory_order_relaxed); }

std::string format_bytes(std::uint64_t bytes) {
  const char* unit[] = {"bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  double v = double(bytes);
  int u = 0;
  while (v >= 1024 && u < 6) v /= 1024, ++u;
  char b[64];
  if (u == 0) std::snprintf(b, sizeof b, "%llu bytes", (unsigned long long)bytes);
  else std::snprintf(b, sizeof b, "%.1f %s", v, unit[u]);
  return b;
}

void reserve_memory(std::uint64_t bytes) {
  const std::uint64_t cap = memory_ceiling();
  std::uint64_t now = in_use.load(std::memory_order_relaxed);
  for (;;) {
    if (cap > 0 && (bytes > cap || now > cap - bytes))
      throw Error("out of memory: an array of " + format_bytes(bytes) + " would take the memory in use (" +
                  format_bytes(now) + ") over the ceiling of " + format_bytes(cap) +
                  " (--max-memory; the default is 80% of physical memory)");
    if (in_use.compare_exchange_weak(now, now + bytes, std::memory_order_relaxed)) return;
  }
}

void release_memory(std::uint64_t bytes) noexcept { in_use.fetch_sub(bytes, std::memory_order_relaxed); }

std::uint64_t parse_memory_size(const std::string& text, const std::string& what) {
  std::size_t i = 0;
  while (i < text.size() && (std::isdigit((unsigned char)text[i]) || text[i] == '.')) ++i;
  const std::string number = text.substr(0, i);
  std::string unit;
  for (std::size_t k = i; k < text.size(); ++k) unit += char(std::toupper((unsigned char)text[k]));
  char* end = nullptr;
  const double v = number.empty() ? NAN : std::strtod(number.c_str(), &end);
  double scale = 0;
  if (unit == "" || unit == "B") scale = 1;
  else if (unit == "K" || unit == "KB" || unit == "KIB") scale = 1024.0;
  else if (unit == "M" || unit == "MB" || unit == "MIB") scale = 1024.0 * 1024;
  else if (unit == "G" || unit == "GB" || unit == "GIB") scale = 1024.0 * 1024 * 1024;
  else if (unit == "T" || unit == "TB" || unit == "TIB") scale = 1024.0 * 1024 * 1024 * 1024;
  const double bytes = v * scale;
  if (!(scale > 0) || number.empty() || end != number.c_str() + number.size() || !(bytes >= 1) || bytes > 1.8e19)
    throw Error(what + ": '" + text + "' is not a memory size (e.g. 4G, 512M, 2000000000)");
  return std::uint64_t(bytes);
}

}  // namespace vseg
