// view_bus.h — handeye-view's side of LCM: HANDEYE_IMAGES (on a URL of their own when given),
// HANDEYE_FEATURES, HANDEYE_STATUS and HANDEYE_ACK in, every message decoded with he_decode_*
// (garbage is counted, never trusted). Images are kept as the newest raw payload only and
// decoded when the window draws, so a window that falls behind drops frames and never holds
// up the bus. Ownership: the Bus owns its LCM instances and every copy it keeps.
#ifndef VIEW_BUS_H
#define VIEW_BUS_H
#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include <lcm/lcm.h>

#include "lcmtypes/handeye_ack_t.h"
#include "lcmtypes/handeye_stereo_image_t.h"

namespace view {

// One feature of the newest FEATURES, with the last position it was seen at (not lost).
struct FeatView {
  std::string name;
  int kind = 0;                        // feature_t KIND_*
  int status[2] = {2, 2};              // feature_t STATUS_* per camera
  double u[2] = {}, v[2] = {};         // px (a line: a point on it)
  double nx[2] = {}, ny[2] = {}, d[2] = {};  // line: n . x = d, px
  bool have_last[2] = {false, false};  // seen (not lost) before
  double lu[2] = {}, lv[2] = {}, lnx[2] = {}, lny[2] = {}, ld[2] = {};
};

struct StatusView {
  bool have = false;
  int state = 0, fault = 0, skill = 0, step = -1, nsteps = 0;
  std::string step_name, message, missing;
  double error_norm = 0, error_px = 0;
  std::vector<std::string> points, lines;  // role features of the running skill
};

// Events per second over the last two seconds (monotonic clock, us).
class Rate {
 public:
  void tick(int64_t now_us);
  double hz(int64_t now_us) const;

 private:
  std::deque<int64_t> t_;
};

class Bus {
 public:
  Bus() = default;
  Bus(const Bus &) = delete;
  Bus &operator=(const Bus &) = delete;
  ~Bus();
  // Joins bus_url (FEATURES, STATUS, ACK, commands out) and images_url (HANDEYE_IMAGES; the
  // same URL: one instance). udpm URLs receiving images get recv_buf_size=4194304 appended.
  // Returns 0 or -1 with *err.
  int open(const std::string &bus_url, const std::string &images_url, const std::string &prefix,
           std::string *err);
  // Handles every message that is ready (at most 64), waiting at most timeout_ms for the first;
  // also drains sigfd (>= 0). Returns the number handled, or -1 on an LCM failure.
  int handle(int timeout_ms, int sigfd);
  // Decodes the newest image pair if one arrived since the last call: 1 and *out (the caller
  // calls handeye_stereo_image_t_decode_cleanup), 0 if none is new, -1 if it does not decode
  // (*why; counted).
  int take_image(handeye_stereo_image_t *out, std::string *why);

  lcm_t *lcm() { return lcm_; }
  std::string channel(const char *base) const { return prefix_ + base; }
  const std::vector<FeatView> &features() const { return feats_; }
  bool have_features() const { return have_feats_; }
  const StatusView &status() const { return status_; }
  int64_t changes() const { return changes_; }       // FEATURES or STATUS received so far
  int64_t bad_messages() const { return bad_; }
  const std::string &last_bad() const { return last_bad_; }
  double image_hz(int64_t now) const { return image_rate_.hz(now); }
  double features_hz(int64_t now) const { return feature_rate_.hz(now); }
  void set_ack_handler(std::function<void(const handeye_ack_t &)> f) { on_ack_ = std::move(f); }

 private:
  static void on_images(const lcm_recv_buf_t *rb, const char *ch, void *user);
  static void on_features(const lcm_recv_buf_t *rb, const char *ch, void *user);
  static void on_status(const lcm_recv_buf_t *rb, const char *ch, void *user);
  static void on_ack_msg(const lcm_recv_buf_t *rb, const char *ch, void *user);
  void bad(const std::string &why);
  // Decodes rb with fn (he/validate.h) into m; a bad message is counted and kept as "bad
  // <channel> message: <why>". Returns false then.
  template <typename T>
  bool decode(const lcm_recv_buf_t *rb, int (*fn)(const void *, size_t, T *, char *, size_t),
              const char *channel, T *m);

  lcm_t *lcm_ = nullptr, *img_ = nullptr;
  std::string prefix_;
  std::vector<uint8_t> raw_;
  bool raw_new_ = false;
  std::vector<FeatView> feats_;
  bool have_feats_ = false;
  StatusView status_;
  int64_t changes_ = 0, bad_ = 0;
  std::string last_bad_;
  Rate image_rate_, feature_rate_;
  std::function<void(const handeye_ack_t &)> on_ack_;
};

// recv_buf_size=4194304 appended to a udpm URL without one (FIELD-NOTES: images are lost
// half the time at the default socket buffer).
std::string image_url(const std::string &url);

}  // namespace view
#endif
