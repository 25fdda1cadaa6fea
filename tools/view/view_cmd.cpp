// Commands with sender/seq, republished until acknowledged (see view_cmd.h).
#include "view_cmd.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "he/channels.h"
#include "he/log.h"
#include "he/time.h"
#include "lcmtypes/handeye_skill_request_t.h"
#include "lcmtypes/handeye_tracker_command_t.h"

namespace view {
namespace {

constexpr int64_t kFirstBackoffUs = 50000, kMaxBackoffUs = 400000, kGiveUpUs = 3000000;

const char *result_name(int r)
{
  switch (r) {
  case HANDEYE_ACK_T_RESULT_APPLIED: return "applied";
  case HANDEYE_ACK_T_RESULT_DUPLICATE: return "applied (duplicate)";
  case HANDEYE_ACK_T_RESULT_SUPERSEDED: return "superseded by a newer command";
  case HANDEYE_ACK_T_RESULT_REFUSED: return "refused";
  }
  return "answered";
}

}  // namespace

void Sender::init(lcm_t *lcm, const std::string &prefix)
{
  lcm_ = lcm;
  prefix_ = prefix;
  sender_ = "handeye-view:" + std::to_string((long)getpid());
}

void Sender::say(const std::string &m, bool err)
{
  message = m, error = err, message_us = he_mono_us();
  if (err) he_warn("%s", m.c_str());
  else he_info("%s", m.c_str());
}

void Sender::send(Pending p)
{
  p.first = he_mono_us();
  p.backoff = kFirstBackoffUs;
  p.next = p.first + p.backoff;
  if (lcm_publish(lcm_, p.channel.c_str(), p.bytes.data(), (unsigned)p.bytes.size()) != 0)
    he_warn("publish on %s failed", p.channel.c_str());
  copies_sent++;
  he_info("sent %s (seq %lld)", p.what.c_str(), (long long)p.seq);
  pend_.push_back(std::move(p));
}

void Sender::corner(const std::string &name, int camera, double u, double v, double a1, double a2)
{
  handeye_tracker_command_t m;
  std::memset(&m, 0, sizeof m);
  m.utime = he_utime_now();
  m.sender = const_cast<char *>(sender_.c_str());
  m.seq = ++seq_;
  m.id = (int32_t)m.seq;
  m.command = HANDEYE_TRACKER_COMMAND_T_CMD_INIT_CORNER;
  m.name = const_cast<char *>(name.c_str());
  m.camera = (int8_t)camera;
  m.x_px[0] = u, m.y_px[0] = v;
  m.angle_rad[0] = a1, m.angle_rad[1] = a2;
  Pending p;
  p.bytes.resize((size_t)handeye_tracker_command_t_encoded_size(&m));
  handeye_tracker_command_t_encode(p.bytes.data(), 0, (int)p.bytes.size(), &m);
  p.channel = prefix_ + HE_CHANNEL_TRACKER_COMMAND;
  p.process = "handeye-tracker";
  char what[160];
  snprintf(what, sizeof what, "CMD_INIT_CORNER %s camera %d at (%.2f, %.2f)", name.c_str(), camera, u, v);
  p.what = what;
  p.seq = m.seq;
  send(std::move(p));
}

void Sender::skill(int8_t command, int8_t skill, const std::string &s, const std::string &what)
{
  handeye_skill_request_t m;
  std::memset(&m, 0, sizeof m);
  char empty[1] = "";
  m.utime = he_utime_now();
  m.sender = const_cast<char *>(sender_.c_str());
  m.seq = ++seq_;
  m.id = (int32_t)m.seq;
  m.command = command;
  m.skill = skill;
  m.p = m.t = m.l = m.m = m.x = m.task_text = empty;
  m.s = s.empty() ? empty : const_cast<char *>(s.c_str());
  Pending p;
  p.bytes.resize((size_t)handeye_skill_request_t_encoded_size(&m));
  handeye_skill_request_t_encode(p.bytes.data(), 0, (int)p.bytes.size(), &m);
  p.channel = prefix_ + HE_CHANNEL_SKILL;
  p.process = "handeyed";
  p.what = what;
  p.seq = m.seq;
  send(std::move(p));
}

void Sender::on_ack(const handeye_ack_t &a)
{
  if (sender_ != a.sender) return;
  for (size_t i = 0; i < pend_.size(); i++) {
    const Pending &p = pend_[i];
    if (p.seq != a.seq || p.process != a.process) continue;
    bool refused = a.result == HANDEYE_ACK_T_RESULT_REFUSED;
    say(p.process + " " + result_name(a.result) + " " + p.what +
            (a.message[0] ? std::string(": ") + a.message : std::string()),
        refused);
    pend_.erase(pend_.begin() + (long)i);
    return;
  }
}

void Sender::poll(int64_t now)
{
  for (size_t i = 0; i < pend_.size();) {
    Pending &p = pend_[i];
    if (now - p.first >= kGiveUpUs) {
      say("no answer from " + p.process + " to " + p.what + " (seq " + std::to_string(p.seq) +
              ") within 3 s: is it running?",
          true);
      pend_.erase(pend_.begin() + (long)i);
      continue;
    }
    if (now >= p.next) {
      lcm_publish(lcm_, p.channel.c_str(), p.bytes.data(), (unsigned)p.bytes.size());
      copies_sent++;
      p.backoff = std::min(2 * p.backoff, kMaxBackoffUs);
      p.next = now + p.backoff;
    }
    i++;
  }
}

}  // namespace view
