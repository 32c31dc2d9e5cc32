/* Uses the installed C ABI without a server. */
#include <footfall/footfall.h>
#include <stdio.h>

int main(void) {
  ff_vec3 p = {0.0f, 1.0f, 0.0f};
  p = ff_direction_to_canonical(FF_FRAME_UNREAL, p);
  if (ff_abi_version() != FF_ABI_VERSION || p.z != 1.0f) return 1;
  printf("consumer_c: ok\n");
  return 0;
}
