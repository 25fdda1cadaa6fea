// handeye-view's LCM side (see view_bus.h).
#include "view_bus.h"

#include <poll.h>

#include <cerrno>

#include "he/channels.h"
#include "he/log.h"
#include "he/proc.h"
#include "he/time.h"
#include "he/validate.h"

namespace view {

void Rate::tick(int64_t now_us)
{
  t_.push_back(now_us);
  while (!t_.empty() && t_.front() < now_us - 2000000) t_.pop_front();
}

double Rate::hz(int64_t now_us) const
{
  if (t_.size() < 2 || now_us - t_.back() > 1000000) return 0;  // stopped
  double span = (t_.back() - t_.front()) * 1e-6;
  return span > 0 ? (double)(t_.size() - 1) / span : 0;
}

std::string image_url(const std::string &url)
{
  std::string u = url;
  if (u.rfind("udpm://", 0) == 0 && u.find("recv_buf_size") == std::string::npos)
    u += (u.find('?') == std::string::npos ? "?" : "&") + std::string("recv_buf_size=4194304");
  return u;
}

Bus::~Bus()
{
  if (img_ && img_ != lcm_) lcm_destroy(img_);
  if (lcm_) lcm_destroy(lcm_);
}

int Bus::open(const std::string &bus_url, const std::string &images_url,
              const std::string &prefix, std::string *err)
{
  prefix_ = prefix;
  bool shared = images_url.empty() || images_url == bus_url;
  std::string bu = shared ? image_url(bus_url) : bus_url;
  lcm_ = lcm_create(bu.c_str());
  if (!lcm_) {
    *err = "cannot join LCM at " + bu;
    return -1;
  }
  img_ = lcm_;
  if (!shared) {
    std::string iu = image_url(images_url);
    img_ = lcm_create(iu.c_str());
    if (!img_) {
      *err = "cannot join the images LCM URL " + iu;
      return -1;
    }
  }
  lcm_subscribe(img_, channel(HE_CHANNEL_IMAGES).c_str(), on_images, this);
  lcm_subscribe(lcm_, channel(HE_CHANNEL_FEATURES).c_str(), on_features, this);
  lcm_subscribe(lcm_, channel(HE_CHANNEL_STATUS).c_str(), on_status, this);
  lcm_subscribe(lcm_, channel(HE_CHANNEL_ACK).c_str(), on_ack_msg, this);
  return 0;
}

int Bus::handle(int timeout_ms, int sigfd)
{
  int handled = 0;
  for (int round = 0; round < 64; round++) {
    struct pollfd fds[3] = {{lcm_get_fileno(lcm_), POLLIN, 0}, {sigfd, POLLIN, 0}, {-1, POLLIN, 0}};
    int n = 2;
    if (img_ != lcm_) fds[n++] = {lcm_get_fileno(img_), POLLIN, 0};
    if (sigfd < 0) fds[1].fd = -1;
    int r = poll(fds, (nfds_t)n, round == 0 ? timeout_ms : 0);
    if (r < 0) return errno == EINTR ? handled : -1;
    if (r == 0) break;
    if (fds[1].revents & POLLIN) he_signals_drain();
    bool any = false;
    if (fds[0].revents & POLLIN) {
      if (lcm_handle(lcm_) != 0) return -1;
      handled++, any = true;
    }
    if (n == 3 && (fds[2].revents & POLLIN)) {
      if (lcm_handle(img_) != 0) return -1;
      handled++, any = true;
    }
    if (!any) break;
  }
  return handled;
}

void Bus::bad(const std::string &why)
{
  bad_++;
  if (why != last_bad_) he_warn("%s", why.c_str());
  last_bad_ = why;
}

// Only the newest payload is kept: decoding waits until the window draws, so pictures the
// window would never show are not decoded.
void Bus::on_images(const lcm_recv_buf_t *rb, const char *, void *user)
{
  Bus *b = static_cast<Bus *>(user);
  const uint8_t *p = static_cast<const uint8_t *>(rb->data);
  b->raw_.assign(p, p + rb->data_size);
  b->raw_new_ = true;
  b->image_rate_.tick(he_mono_us());
}

int Bus::take_image(handeye_stereo_image_t *out, std::string *why)
{
  if (!raw_new_) return 0;
  raw_new_ = false;
  char w[256];
  if (he_decode_stereo_image(raw_.data(), raw_.size(), out, w, sizeof w) != HE_OK) {
    *why = std::string("bad HANDEYE_IMAGES message: ") + w;
    bad(*why);
    return -1;
  }
  return 1;
}

template <typename T>
bool Bus::decode(const lcm_recv_buf_t *rb, int (*fn)(const void *, size_t, T *, char *, size_t),
                 const char *channel, T *m)
{
  char w[256];
  if (fn(rb->data, rb->data_size, m, w, sizeof w) == HE_OK) return true;
  bad(std::string("bad ") + channel + " message: " + w);
  return false;
}

void Bus::on_features(const lcm_recv_buf_t *rb, const char *, void *user)
{
  Bus *b = static_cast<Bus *>(user);
  handeye_features_t m;
  if (!b->decode(rb, he_decode_features, "HANDEYE_FEATURES", &m)) return;
  std::vector<FeatView> next;
  for (int i = 0; i < m.nfeatures; i++) {
    const handeye_feature_t &f = m.features[i];
    FeatView v;
    for (const FeatView &o : b->feats_)
      if (o.name == f.name) v = o;   // keeps the last positions
    v.name = f.name, v.kind = f.kind;
    for (int c = 0; c < 2; c++) {
      v.status[c] = f.status[c];
      v.u[c] = f.u_px[c], v.v[c] = f.v_px[c], v.nx[c] = f.nx[c], v.ny[c] = f.ny[c], v.d[c] = f.d_px[c];
      if (f.status[c] != HANDEYE_FEATURE_T_STATUS_LOST) {
        v.have_last[c] = true;
        v.lu[c] = v.u[c], v.lv[c] = v.v[c], v.lnx[c] = v.nx[c], v.lny[c] = v.ny[c], v.ld[c] = v.d[c];
      }
    }
    next.push_back(v);
  }
  handeye_features_t_decode_cleanup(&m);
  b->feats_ = next;
  b->have_feats_ = true;
  b->changes_++;
  b->feature_rate_.tick(he_mono_us());
}

void Bus::on_status(const lcm_recv_buf_t *rb, const char *, void *user)
{
  Bus *b = static_cast<Bus *>(user);
  handeye_status_t m;
  if (!b->decode(rb, he_decode_status, "HANDEYE_STATUS", &m)) return;
  StatusView &s = b->status_;
  s.have = true;
  s.state = m.state, s.fault = m.fault, s.skill = m.skill, s.step = m.step, s.nsteps = m.nsteps;
  s.step_name = m.step_name, s.message = m.message, s.missing = m.missing;
  s.error_norm = m.error_norm, s.error_px = m.error_px;
  s.points.assign(m.point_names, m.point_names + m.npoints);
  s.lines.assign(m.line_names, m.line_names + m.nlines);
  handeye_status_t_decode_cleanup(&m);
  b->changes_++;
}

void Bus::on_ack_msg(const lcm_recv_buf_t *rb, const char *, void *user)
{
  Bus *b = static_cast<Bus *>(user);
  handeye_ack_t m;
  if (!b->decode(rb, he_decode_ack, "HANDEYE_ACK", &m)) return;
  if (b->on_ack_) b->on_ack_(m);
  handeye_ack_t_decode_cleanup(&m);
}

}  // namespace view
