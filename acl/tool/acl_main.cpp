// piconet-acl: decode, encode and inspect FIPA-ACL messages.
#include <cstdio>
int main() {
  std::fputs("piconet-acl: not built yet\n", stderr);
  return 2;
}
