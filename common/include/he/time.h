/* he/time.h — clocks. utime (wall clock, us since the epoch) stamps messages; the monotonic clock
 * measures staleness and periods, so a wall-clock jump never makes input look fresh. */
#ifndef HE_TIME_H
#define HE_TIME_H
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Wall clock, microseconds since the epoch (CLOCK_REALTIME). */
int64_t he_utime_now(void);
/* Monotonic clock, microseconds (CLOCK_MONOTONIC), for periods and staleness. */
int64_t he_mono_us(void);
/* Sleeps for us microseconds (restarted on EINTR unless a stop was requested). */
void he_sleep_us(int64_t us);

#ifdef __cplusplus
}
#endif
#endif
