// Edge segment fit (see trk_edge.h). Fixed-size scratch on the stack: no allocation.
#include "trk_edge.h"

#include <algorithm>
#include <cmath>

namespace trk {
namespace {

constexpr int kMaxSamples = 512;   // rows/columns per segment (length_px is capped to this)
constexpr int kLevelPx = 3;        // pixels averaged per side for the grey levels

// Image accessed in (s, l) coordinates: s along the scan (across the edge), l along the edge.
struct View {
  const Image &img;
  bool rows;  // true: s = x, l = y
  int smax() const { return rows ? img.width : img.height; }
  int lmax() const { return rows ? img.height : img.width; }
  int get(int s, int l) const { return rows ? img.at(s, l) : img.at(l, s); }
  // derivative across the edge at (k, l): two pixels each side
  int grad(int k, int l) const
  {
    return get(k + 1, l) + get(k + 2, l) - get(k - 1, l) - get(k - 2, l);
  }
};

struct Sample {
  int l;
  int ka, kb;  // area-rule window, inclusive
  double s;    // sub-pixel crossing
};

double median_of(double *v, int n)
{
  std::nth_element(v, v + n / 2, v + n);
  return v[n / 2];
}

struct LineFit {
  double a = 0, b = 0, lm = 0;  // s = a + b (l - lm)
  int ninl = 0;
  double rms = 0, sxx = 0;
};

// Robust least squares of s on l over samples; marks outliers in inl. Starts from the
// predicted slope b0 and the median intercept, so that a few far samples at one end (a row
// past a corner that caught the other arm) cannot lever the first fit.
bool fit_line(const Sample *sm, int n, bool *inl, LineFit *f, double b0)
{
  if (n < 3) return false;
  {
    double lm = 0, r[kMaxSamples], ar[kMaxSamples];
    for (int i = 0; i < n; i++) lm += sm[i].l;
    lm /= n;
    for (int i = 0; i < n; i++) r[i] = sm[i].s - b0 * (sm[i].l - lm);
    for (int i = 0; i < n; i++) ar[i] = r[i];
    double a0 = median_of(ar, n);
    for (int i = 0; i < n; i++) ar[i] = std::fabs(r[i] - a0);
    double thr = std::max(3.0 * 1.4826 * median_of(ar, n), 0.5);
    int m = 0;
    for (int i = 0; i < n; i++) m += (inl[i] = std::fabs(r[i] - a0) <= thr);
    if (m < 3) return false;
  }
  for (int iter = 0; iter < 4; iter++) {
    double sw = 0, sl = 0, ss = 0;
    for (int i = 0; i < n; i++)
      if (inl[i]) sw += 1, sl += sm[i].l, ss += sm[i].s;
    if (sw < 3) return false;
    double lm = sl / sw, sm_ = ss / sw, sxy = 0, sxx = 0;
    for (int i = 0; i < n; i++)
      if (inl[i]) {
        double dl = sm[i].l - lm;
        sxy += dl * (sm[i].s - sm_);
        sxx += dl * dl;
      }
    if (sxx <= 0) return false;
    f->b = sxy / sxx, f->a = sm_, f->lm = lm, f->sxx = sxx;
    double ar[kMaxSamples];
    int na = 0;
    for (int i = 0; i < n; i++)
      if (inl[i]) ar[na++] = std::fabs(sm[i].s - (f->a + f->b * (sm[i].l - lm)));
    double thr = std::max(3.0 * 1.4826 * median_of(ar, na), 0.35);
    bool changed = false;
    int ninl = 0;
    double se = 0;
    for (int i = 0; i < n; i++) {
      double r = std::fabs(sm[i].s - (f->a + f->b * (sm[i].l - lm)));
      bool now = r <= thr;
      if (now != inl[i]) changed = true;
      inl[i] = now;
      if (now) ninl++, se += r * r;
    }
    f->ninl = ninl;
    f->rms = ninl > 2 ? std::sqrt(se / (ninl - 2)) : 0.0;
    if (!changed) break;
  }
  return f->ninl >= 3;
}

// Grey levels on the -s side (A) and +s side (B) of the windows (medians over samples).
bool levels(const View &v, const Sample *sm, int n, double *A, double *B)
{
  double as[kMaxSamples], bs[kMaxSamples];
  for (int i = 0; i < n; i++) {
    int a = 0, b = 0;
    for (int m = 1; m <= kLevelPx; m++) {
      a += v.get(sm[i].ka - m, sm[i].l);
      b += v.get(sm[i].kb + m, sm[i].l);
    }
    as[i] = a / (double)kLevelPx;
    bs[i] = b / (double)kLevelPx;
  }
  if (n < 1) return false;
  *A = median_of(as, n);
  *B = median_of(bs, n);
  return true;
}

// Area rule (trk_edge.h) in the window ka..kb.
double crossing(const View &v, const Sample &sm, double A, double B)
{
  double sum = 0, inv = 1.0 / (B - A);
  for (int m = sm.ka; m <= sm.kb; m++) sum += (v.get(m, sm.l) - A) * inv;
  return sm.kb + 0.5 - sum;
}

// One segment fit in (s, l) coordinates: the predicted edge, the search window and the
// margins kept from the image border.
struct Scan {
  View v;
  double tx, ty;        // predicted direction in the image frame
  double cs, cl;        // predicted point
  double slope;         // ds/dl of the predicted edge, |slope| <= 1
  int pol_s;            // grey change along +s (0 = unknown)
  int hw;               // half-width of the pass-1 area window
  double wpad;          // padding of the pass-2/3 windows
  int R;                // pass-1 search half-width along s
  int margin;           // samples kept this far from the image border
  int l0, l1;           // rows (or columns) scanned, inclusive

  Scan(const Image &img, const EdgeParams &p, double cx, double cy, double theta, int polarity,
       double search_px)
      : v{img, std::fabs(std::sin(theta)) >= std::fabs(std::cos(theta))}
  {
    tx = std::cos(theta), ty = std::sin(theta);
    cs = v.rows ? cx : cy, cl = v.rows ? cy : cx;
    double ts = v.rows ? tx : ty, tl = v.rows ? ty : tx;
    slope = ts / tl;
    double ns_sign = v.rows ? -ty : tx;  // s-component of n = (-ty, tx)
    int ns = ns_sign >= 0 ? 1 : -1;
    pol_s = polarity * ns;
    double search = search_px > 0 ? search_px : p.search_px;
    double blur = std::max(0.0, std::min(p.blur_px, 5.0));
    hw = 2 + (int)std::ceil(2.5 * blur);
    wpad = 0.25 + 2.5 * blur;
    R = (int)std::ceil(search / std::fabs(tl)) + 1;
    margin = hw + kLevelPx + 3;
    double half = 0.5 * std::min(p.length_px, (double)kMaxSamples - 2) * std::fabs(tl);
    l0 = std::max((int)std::ceil(cl - half), 0);
    l1 = std::min((int)std::floor(cl + half), v.lmax() - 1);
  }
};

// Pass 1: the strongest derivative in each row of the search window. Fills sm and the sign
// of each derivative in gsg; *nrows counts the rows scanned. Returns the samples found.
int scan_rows(const Scan &sc, const EdgeParams &p, Sample *sm, int *gsg, int *nrows)
{
  const View &v = sc.v;
  int n = 0;
  *nrows = 0;
  for (int l = sc.l0; l <= sc.l1 && n < kMaxSamples; l++) {
    (*nrows)++;
    double sp = sc.cs + (l - sc.cl) * sc.slope;
    if (!std::isfinite(sp) || std::fabs(sp) > 1e6) continue;
    int kc = (int)std::lround(sp);
    int ka = std::max(kc - sc.R, sc.margin), kb = std::min(kc + sc.R, v.smax() - 1 - sc.margin);
    int best = 0, bk = -1;
    for (int k = ka; k <= kb; k++) {
      int g = v.grad(k, l);
      int score = sc.pol_s ? sc.pol_s * g : std::abs(g);
      if (score > best) best = score, bk = k;
    }
    if (bk < 0 || best < p.min_contrast) continue;
    sm[n] = {l, bk - sc.hw, bk + sc.hw, 0.0};
    gsg[n] = v.grad(bk, l) > 0 ? 1 : -1;
    n++;
  }
  return n;
}

// Polarity not given: takes the majority sign into *pol_s and keeps only the samples of that
// sign. Returns the samples kept.
int keep_majority(Sample *sm, const int *gsg, int n, int *pol_s)
{
  int sum = 0;
  for (int i = 0; i < n; i++) sum += gsg[i];
  *pol_s = sum >= 0 ? 1 : -1;
  int m = 0;
  for (int i = 0; i < n; i++)
    if (gsg[i] == *pol_s) sm[m++] = sm[i];
  return m;
}

// Passes 2, 3: the smallest window holding the fitted line's crossing of each row; rows whose
// derivative there has the wrong sign or is weak (occluded, past the end of the edge) are
// dropped. Returns the samples kept.
int resample(const Scan &sc, const EdgeParams &p, const LineFit &f, Sample *sm)
{
  const View &v = sc.v;
  int m = 0;
  double hb = 0.5 * std::fabs(f.b);
  for (int l = sc.l0; l <= sc.l1 && m < kMaxSamples; l++) {
    double s = f.a + f.b * (l - f.lm);
    if (!std::isfinite(s) || std::fabs(s) > 1e6) continue;
    int k = (int)std::lround(s);
    int ka = (int)std::lround(s - hb - sc.wpad), kb = (int)std::lround(s + hb + sc.wpad);
    if (ka < sc.margin - 1 || kb > v.smax() - sc.margin) continue;
    if (sc.pol_s * v.grad(k, l) < p.min_contrast) continue;
    sm[m++] = {l, ka, kb, 0.0};
  }
  return m;
}

// Three passes of levels, area-rule crossings and a robust line fit, the window narrowed to
// the fitted line between passes. Returns false where the edge is lost.
bool fit_passes(const Scan &sc, const EdgeParams &p, Sample *sm, int n, LineFit *f, double *A,
                double *B)
{
  bool inl[kMaxSamples];
  for (int pass = 0; pass < 3; pass++) {
    if (!levels(sc.v, sm, n, A, B) || (*B - *A) * sc.pol_s < p.min_contrast) return false;
    for (int i = 0; i < n; i++) sm[i].s = crossing(sc.v, sm[i], *A, *B);
    if (!fit_line(sm, n, inl, f, pass == 0 ? sc.slope : f->b)) return false;
    if (pass == 2) break;
    n = resample(sc, p, *f, sm);
    if (n < 3) return false;
  }
  return true;
}

// The fitted line back in the image frame, with its uncertainty.
void to_image(const Scan &sc, const LineFit &f, double A, double B, double cx, double cy,
              EdgeFit *out)
{
  bool rows = sc.v.rows;
  double nb = std::sqrt(1.0 + f.b * f.b);
  double ux = rows ? f.b / nb : 1.0 / nb, uy = rows ? 1.0 / nb : f.b / nb;
  if (ux * sc.tx + uy * sc.ty < 0) ux = -ux, uy = -uy;
  double sq = f.a + f.b * (sc.cl - f.lm);
  double qx = rows ? sq : sc.cl, qy = rows ? sc.cl : sq;
  double along = (cx - qx) * ux + (cy - qy) * uy;
  out->px = qx + along * ux;
  out->py = qy + along * uy;
  out->tx = ux;
  out->ty = uy;
  double nsx = rows ? -uy : ux;  // s-component of the fitted normal n = (-uy, ux)
  out->polarity = sc.pol_s * (nsx >= 0 ? 1 : -1);
  out->contrast = std::fabs(B - A);
  out->ninliers = f.ninl;
  out->rms_px = f.rms;
  double rms = std::max(f.rms, 0.01);
  double dl = sc.cl - f.lm;
  double sig_s = rms * std::sqrt(1.0 / f.ninl + dl * dl / f.sxx);
  out->sigma_d_px = sig_s / nb;  // offset across the line = offset along s * cos
  out->sigma_theta = rms / std::sqrt(f.sxx) / (1.0 + f.b * f.b);
  out->found = std::isfinite(out->px) && std::isfinite(out->py) && std::isfinite(out->tx) &&
               std::isfinite(out->ty) && std::isfinite(out->sigma_d_px) &&
               std::isfinite(out->sigma_theta);
}

EdgeFit fit_one(const Image &img, const EdgeParams &p, double cx, double cy, double theta,
                int polarity, double search_px)
{
  EdgeFit out;
  if (!img.data || img.width < 16 || img.height < 16 || !std::isfinite(cx) || !std::isfinite(cy) ||
      !std::isfinite(theta))
    return out;
  Scan sc(img, p, cx, cy, theta, polarity, search_px);
  Sample sm[kMaxSamples];
  int gsg[kMaxSamples];
  int n = scan_rows(sc, p, sm, gsg, &out.nsamples);
  if (n < 3) return out;
  if (!sc.pol_s) {
    n = keep_majority(sm, gsg, n, &sc.pol_s);
    if (n < 3) return out;
  }
  double A, B;
  LineFit f;
  if (!fit_passes(sc, p, sm, n, &f, &A, &B)) return out;
  // a fit that turned too far found another edge (a corner's other arm, clutter)
  if (std::fabs(std::atan(f.b) - std::atan(sc.slope)) > p.max_turn_rad) return out;
  to_image(sc, f, A, B, cx, cy, &out);
  return out;
}

}  // namespace

EdgeFit edge_fit(const Image &img, const EdgeParams &p, double cx, double cy, double theta,
                 int polarity, double search_px)
{
  if (polarity) return fit_one(img, p, cx, cy, theta, polarity > 0 ? 1 : -1, search_px);
  // polarity not yet known: fit both and keep the one with more rows fitted (then the nearer).
  // Taking the stronger derivative row by row would mix a corner's two arms where a row
  // crosses both (arms near 45 degrees).
  EdgeFit a = fit_one(img, p, cx, cy, theta, 1, search_px);
  EdgeFit b = fit_one(img, p, cx, cy, theta, -1, search_px);
  if (!a.found || !b.found) return a.found ? a : b;
  if (a.ninliers != b.ninliers) return a.ninliers > b.ninliers ? a : b;
  double da = std::hypot(a.px - cx, a.py - cy), db = std::hypot(b.px - cx, b.py - cy);
  return da <= db ? a : b;
}

bool line_intersect(double p1x, double p1y, double t1x, double t1y, double p2x, double p2y,
                    double t2x, double t2y, double *x, double *y)
{
  double den = t1x * t2y - t1y * t2x;  // sin of the angle between unit directions
  if (std::fabs(den) < 1e-6) return false;
  double s = ((p2x - p1x) * t2y - (p2y - p1y) * t2x) / den;
  *x = p1x + s * t1x;
  *y = p1y + s * t1y;
  return std::isfinite(*x) && std::isfinite(*y);
}

}  // namespace trk
