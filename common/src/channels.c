#include "he/channels.h"

#include <ctype.h>
#include <stdio.h>
#include <string.h>

int he_channel_name(char *out, size_t n, const char *prefix, const char *base)
{
  if (!out || !base || n == 0) return -1;
  if (!prefix) prefix = "";
  size_t lp = strlen(prefix);
  if (lp > HE_CHANNEL_PREFIX_MAX) return -1;
  for (size_t i = 0; i < lp; i++)
    if (!isalnum((unsigned char)prefix[i]) && prefix[i] != '_') return -1;
  int w = snprintf(out, n, "%s%s", prefix, base);
  return (w < 0 || (size_t)w >= n) ? -1 : 0;
}
