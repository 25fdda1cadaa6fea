/* he/channels.h — LCM channel names, from the one list lcmtypes/channels.txt.
 *
 * A config may set a prefix so two systems share one network: the channel used is
 * prefix + base name, e.g. "LAB2_" + "HANDEYE_TWIST". */
#ifndef HE_CHANNELS_H
#define HE_CHANNELS_H
#include <stddef.h>

/* The channel names, HE_CHANNEL_IMAGES "HANDEYE_IMAGES" ... HE_CHANNEL_ACK, and
 * HE_CHANNEL_LIST(X), X(NAME, "channel", type) per channel with its message type handeye_<type>:
 * generated from lcmtypes/channels.txt, the list the Python tools read too (hetools.channels). */
#include "lcmtypes/handeye_channels.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HE_CHANNEL_PREFIX_MAX 32
#define HE_CHANNEL_NAME_MAX   64

/* Writes prefix + base into out (size n). prefix may be NULL or "". A prefix must be at most
 * HE_CHANNEL_PREFIX_MAX chars of [A-Za-z0-9_]. Returns 0, or -1 if the prefix is invalid or
 * the result does not fit. */
int he_channel_name(char *out, size_t n, const char *prefix, const char *base);

#ifdef __cplusplus
}
#endif
#endif
