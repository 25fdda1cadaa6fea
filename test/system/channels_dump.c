/* channels_dump — prints the C side of the channel list (he/channels.h: HE_CHANNEL_<NAME> and
 * HE_CHANNEL_LIST) for test_system_names, one line per channel:
 *   NAME channel type fingerprint
 * the fingerprint (16 hex digits) from the C code lcm-gen generated for handeye_<type>: a type
 * of the list that is not a generated type does not link. */
#include <inttypes.h>
#include <stdint.h>
#include <stdio.h>

#include "he/channels.h"

#define DECLARE(nm, ch, type) int64_t __handeye_##type##_get_hash(void);
HE_CHANNEL_LIST(DECLARE)
#undef DECLARE

int main(void)
{
#define PRINT(nm, ch, type)                                                                     \
  printf("%s %s %s %016" PRIx64 "\n", #nm, HE_CHANNEL_##nm, #type,                              \
         (uint64_t)__handeye_##type##_get_hash());
  HE_CHANNEL_LIST(PRINT)
#undef PRINT
  return 0;
}
