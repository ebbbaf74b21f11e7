// A plug-in that misbehaves on purpose, once the match is under way (its 10th tick), as
// chosen at build time: MISBEHAVIOUR 1 segfaults, 2 aborts, 3 loops for ever, 4 allocates
// without end, 5 looks for the server's descriptors and reports the open ones as its error
// ("descriptors [0 1 2 3]"). Until then it stands still. For the tests of process isolation.
#include <dirent.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "omniteam/strategy_plugin.h"

namespace {

int ticks = 0;

void* create(const char*, int, unsigned long long) { return &ticks; }
void destroy(void*) {}

int tick(void*, const omniteam_snapshot*, omniteam_command*, int, char* error, int error_size) {
  if (++ticks < 10) return 0;
  (void)error;
  (void)error_size;
#if MISBEHAVIOUR == 1
  volatile int* nowhere = nullptr;
  *nowhere = 1;
#elif MISBEHAVIOUR == 2
  std::abort();
#elif MISBEHAVIOUR == 3
  volatile unsigned long spin = 0;
  for (;;) {
    spin = spin + 1;
  }
#elif MISBEHAVIOUR == 4
  static std::vector<char*> hoard;
  for (;;) {
    char* block = static_cast<char*>(std::malloc(64 << 20));
    if (block == nullptr) std::abort();  // what a careless plug-in does when memory runs out
    std::memset(block, 1, 64 << 20);
    hoard.push_back(block);
  }
#elif MISBEHAVIOUR == 5
  if (ticks > 10) return 0;
  DIR* dir = ::opendir("/proc/self/fd");
  if (dir == nullptr) return 0;
  std::vector<int> open;
  while (const dirent* entry = ::readdir(dir)) {
    if (entry->d_name[0] == '.') continue;
    const int fd = std::atoi(entry->d_name);
    if (fd != ::dirfd(dir)) open.push_back(fd);
  }
  ::closedir(dir);
  std::sort(open.begin(), open.end());
  std::string text = "descriptors [";
  for (std::size_t i = 0; i < open.size(); ++i) text += (i > 0 ? " " : "") + std::to_string(open[i]);
  text += "]";
  std::snprintf(error, static_cast<std::size_t>(error_size), "%s", text.c_str());
  return 1;
#endif
  return 0;
}

const omniteam_strategy kTable = {OMNITEAM_STRATEGY_ABI_VERSION, "misbehaving", create, destroy, tick};

}  // namespace

extern "C" __attribute__((visibility("default"))) const omniteam_strategy* omniteam_strategy_entry(void) {
  return &kTable;
}
