// Must NOT link: uses the heap. The test target.link_forbids_heap builds it and expects the
// build to fail (the firmware link forbids malloc/new/exceptions).
#include <cstdlib>

int main() {
  void* p = std::malloc(16);
  std::free(p);
  return p != nullptr ? 0 : 1;
}
