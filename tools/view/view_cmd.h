// view_cmd.h — commands from the operator's window, delivered as DESIGN.md 2 asks: each new
// command gets the next sequence number of this sender ("handeye-view:<pid>"), and the same
// message is republished (50 ms, doubling to at most 400 ms) until an ack_t from the process
// it addresses (handeye-tracker for HANDEYE_TRACKER_COMMAND, handeyed for HANDEYE_SKILL) names
// this sender and seq; after 3 s without one it gives up and says so. Nothing here blocks.
#ifndef VIEW_CMD_H
#define VIEW_CMD_H
#include <cstdint>
#include <string>
#include <vector>

#include <lcm/lcm.h>

#include "lcmtypes/handeye_ack_t.h"

namespace view {

class Sender {
 public:
  // lcm: not owned. prefix: channel prefix.
  void init(lcm_t *lcm, const std::string &prefix);
  // CMD_INIT_CORNER name in camera at (u, v) px with arms a1, a2 (rad).
  void corner(const std::string &name, int camera, double u, double v, double a1, double a2);
  // skill_request_t: command CMD_*, skill SKILL_* (CMD_SKILL), s = the S role's feature.
  void skill(int8_t command, int8_t skill, const std::string &s, const std::string &what);
  // An ack_t from the bus (any sender: those of others are ignored).
  void on_ack(const handeye_ack_t &a);
  // Republishes what is due, gives up on what timed out. now: monotonic us.
  void poll(int64_t now);

  const std::string &sender() const { return sender_; }
  int pending() const { return (int)pend_.size(); }
  // The last event for the window: text, whether it is an error, when (monotonic us).
  std::string message;
  bool error = false;
  int64_t message_us = 0;
  int64_t copies_sent = 0;     // every publish, first copies and repeats

 private:
  struct Pending {
    std::vector<uint8_t> bytes;
    std::string channel, process, what;
    int64_t seq = 0, first = 0, next = 0, backoff = 0;
  };
  void send(Pending p);
  void say(const std::string &m, bool err);
  lcm_t *lcm_ = nullptr;
  std::string prefix_, sender_;
  int64_t seq_ = 0;
  std::vector<Pending> pend_;
};

}  // namespace view
#endif
