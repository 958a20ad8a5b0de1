// follower: the piconet master.
#include <cstdio>
int main() {
  std::fputs("follower: not built yet\n", stderr);
  return 2;
}
