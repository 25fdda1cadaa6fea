// Edge segment fit (see trk_edge.h). Fixed-size scratch on the stack: no allocation.
#include "trk_edge.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace trk {
namespace {

constexpr int kMaxSamples = 512;   // rows/columns per segment (length_px is capped to this)
constexpr int kLevelPx = 3;        // pixels averaged per side for the grey levels

// Image accessed in (s, l) coordinates: s along the scan (across the edge), l along the edge.
struct View {
  const uint8_t *base;
  std::ptrdiff_t ds, dl;  // pointer steps of +1 in s and in l
  int smax_, lmax_;
  bool rows;  // true: s = x, l = y
  View(const Image &img, bool rows_)
      : base(img.data), ds(rows_ ? 1 : img.stride), dl(rows_ ? img.stride : 1),
        smax_(rows_ ? img.width : img.height), lmax_(rows_ ? img.height : img.width), rows(rows_)
  {
  }
  int smax() const { return smax_; }
  int lmax() const { return lmax_; }
  const uint8_t *at(int s, int l) const { return base + s * ds + l * dl; }
  int get(int s, int l) const { return *at(s, l); }
  // derivative across the edge at (k, l): two pixels each side
  int grad(int k, int l) const
  {
    const uint8_t *q = at(k, l);
    return q[ds] + q[2 * ds] - q[-ds] - q[-2 * ds];
  }
};

struct Sample {
  int l;
  int ka, kb;  // area-rule window, inclusive
  double s;    // sub-pixel crossing
};

// x rounded to the nearest integer, halves up (|x| <= 1e6): lround without the library call.
int round_px(double x)
{
  double y = x + 0.5;
  int t = (int)y;
  return t - (t > y);
}

// The median (the element of rank n / 2) of v[0..n-1]; may reorder v. Up to 32 values, by
// counting ranks over a fixed-size copy (no data-dependent branches in the inner loop, which
// the compiler vectorises): faster than a selection for the ~20 rows of a segment.
double median_of(double *v, int n)
{
  constexpr int kSmall = 32;
  if (n > kSmall) {
    std::nth_element(v, v + n / 2, v + n);
    return v[n / 2];
  }
  double w[kSmall];
  for (int j = 0; j < kSmall; j++) w[j] = j < n ? v[j] : HUGE_VAL;
  int k = n / 2;
  for (int i = 0; i < n; i++) {
    double x = w[i];
    int below = 0;  // values before x in the sorted order (ties broken by index)
    for (int j = 0; j < kSmall; j++) below += (w[j] < x) | ((w[j] == x) & (j < i));
    if (below == k) return x;
  }
  return v[0];  // (not reached: some value has rank k)
}

struct LineFit {
  double a = 0, b = 0, lm = 0;  // s = a + b (l - lm)
  int ninl = 0;
  double rms = 0, sxx = 0;
  bool pixel = false;             // refined on the pixels (pixel_refine): caa, cab, cbb hold
  double caa = 0, cab = 0, cbb = 0;  // the covariance of (a, b) then, px^2, px, 1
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
    const uint8_t *qa = v.at(sm[i].ka, sm[i].l), *qb = v.at(sm[i].kb, sm[i].l);
    for (int m = 1; m <= kLevelPx; m++) a += qa[-m * v.ds], b += qb[m * v.ds];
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
  int sum = 0;
  const uint8_t *q = v.at(sm.ka, sm.l);
  for (int m = sm.ka; m <= sm.kb; m++, q += v.ds) sum += *q;
  return sm.kb + 0.5 - (sum - (sm.kb - sm.ka + 1) * A) / (B - A);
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
      : v(img, std::fabs(std::sin(theta)) >= std::fabs(std::cos(theta)))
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
    int kc = round_px(sp);
    int ka = std::max(kc - sc.R, sc.margin), kb = std::min(kc + sc.R, v.smax() - 1 - sc.margin);
    int best = 0, bk = -1;
    const std::ptrdiff_t ds = v.ds;
    const uint8_t *q = v.at(ka + 3, l);  // the pixel entering the derivative's reach
    int m2 = q[-5 * ds], m1 = q[-4 * ds], c0 = q[-3 * ds], p1 = q[-2 * ds], p2 = q[-ds];
    for (int k = ka; k <= kb; k++, q += ds) {
      int g = p1 + p2 - m1 - m2;  // v.grad(k, l), each pixel read once
      int score = sc.pol_s ? sc.pol_s * g : std::abs(g);
      if (score > best) best = score, bk = k;
      m2 = m1, m1 = c0, c0 = p1, p1 = p2, p2 = *q;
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
    int k = round_px(s);
    int ka = round_px(s - hb - sc.wpad), kb = round_px(s + hb + sc.wpad);
    if (ka < sc.margin - 1 || kb > v.smax() - sc.margin) continue;
    if (sc.pol_s * v.grad(k, l) < p.min_contrast) continue;
    sm[m++] = {l, ka, kb, 0.0};
  }
  return m;
}

// The integral of clamp(t, 0, 1) from 0 to z.
double clamp_integral(double z) { return z <= 0 ? 0.0 : z < 1 ? 0.5 * z * z : z - 0.5; }

// Normal equations of one Gauss–Newton step of the pixel model (pixel_refine) at s = a + b dl:
// JtJ (aa, ab, bb) and Jtr (ra, rb) summed over the pixels the line crosses in the inlier rows
// (rows whose pixels leave the margins skipped); se the squared residuals, m the pixels.
struct Normal {
  double aa = 0, ab = 0, bb = 0, ra = 0, rb = 0, se = 0;
  int m = 0;
};

void pixel_normal(const Scan &sc, const Sample *sm, int n, const bool *inl, double lm, double a,
                  double b, double A, double C, Normal *ne)
{
  const View &v = sc.v;
  for (int i = 0; i < n; i++) {
    if (!inl[i]) continue;
    double dl = sm[i].l - lm;
    double s0 = a + b * (dl - 0.5), s1 = a + b * (dl + 0.5);
    double lo = std::min(s0, s1), hi = std::max(s0, s1), w = hi - lo;
    int k0 = round_px(lo), k1 = round_px(hi);
    if (k0 < sc.margin || k1 > v.smax() - 1 - sc.margin) continue;
    const uint8_t *q = v.at(k0, sm[i].l);
    for (int k = k0; k <= k1; k++, q += v.ds) {
      // c: the pixel's fraction on the +s side; h: the row's fraction of the line in it;
      // at: the line's mean dl in it
      double h = 1, c, at = dl;
      if (w < 1e-6) {
        c = std::min(std::max(k + 0.5 - lo, 0.0), 1.0);
      } else {
        double e0 = std::max(lo, k - 0.5), e1 = std::min(hi, k + 0.5);
        h = std::max(e1 - e0, 0.0) / w;
        c = (clamp_integral(k + 0.5 - lo) - clamp_integral(k + 0.5 - hi)) / w;
        at = (0.5 * (e0 + e1) - a) / b;
      }
      double r = *q - (A + C * c), ja = -C * h, jb = ja * at;
      ne->aa += ja * ja, ne->ab += ja * jb, ne->bb += jb * jb;
      ne->ra += ja * r, ne->rb += jb * r, ne->se += r * r;
      ne->m++;
    }
  }
}

// The line refined on the pixels it crosses: Gauss–Newton on (a, b) of the exact-coverage
// model p = A + (B - A) c(a, b), c the area of the pixel on the +s side of the line, over the
// inlier rows. Every pixel enters with the weight its information carries (the maximum
// likelihood estimate under Gaussian noise), where the area rule weights every pixel of its
// window alike. Keeps *f (false) if the steps do not settle within 0.5 px of it.
bool pixel_refine(const Scan &sc, const Sample *sm, int n, const bool *inl, double A, double B,
                  LineFit *f)
{
  double a = f->a, b = f->b;
  Normal ne;
  for (int it = 0; it < 4; it++) {
    ne = Normal();
    pixel_normal(sc, sm, n, inl, f->lm, a, b, A, B - A, &ne);
    double det = ne.aa * ne.bb - ne.ab * ne.ab;
    if (ne.m < 4 || !(det > 1e-12 * ne.aa * ne.bb)) return false;
    double da = (ne.bb * ne.ra - ne.ab * ne.rb) / det, db = (ne.aa * ne.rb - ne.ab * ne.ra) / det;
    a += da, b += db;
    if (!std::isfinite(a) || !std::isfinite(b) || std::fabs(a - f->a) > 0.5 ||
        std::fabs(b - f->b) > 0.1)
      return false;
    if (std::fabs(da) < 1e-4 && std::fabs(db) < 1e-5) break;
  }
  double var = ne.se / std::max(ne.m - 2, 1);
  double det = ne.aa * ne.bb - ne.ab * ne.ab;
  f->a = a, f->b = b, f->pixel = true;
  f->caa = var * ne.bb / det, f->cab = -var * ne.ab / det, f->cbb = var * ne.aa / det;
  return true;
}

// Passes of levels, area-rule crossings and a robust line fit, the window narrowed to the
// fitted line between passes: three, or two and the refinement on the pixels (pixel_refine)
// when the images are not blurred (its model is the unblurred edge). Returns false where the
// edge is lost.
bool fit_passes(const Scan &sc, const EdgeParams &p, Sample *sm, int n, LineFit *f, double *A,
                double *B)
{
  bool inl[kMaxSamples];
  bool pixel = p.pixel_fit && p.blur_px <= 0;
  int passes = pixel ? 2 : 3;
  for (int pass = 0; pass < passes; pass++) {
    // with the refinement the first pass's grey levels serve every pass: the narrower
    // windows' level pixels are no better, and each median pair costs as much as a pass
    bool need_levels = pass == 0 || !pixel;
    if (need_levels && (!levels(sc.v, sm, n, A, B) || (*B - *A) * sc.pol_s < p.min_contrast))
      return false;
    for (int i = 0; i < n; i++) sm[i].s = crossing(sc.v, sm[i], *A, *B);
    if (!fit_line(sm, n, inl, f, pass == 0 ? sc.slope : f->b)) return false;
    if (pass == passes - 1) break;
    n = resample(sc, p, *f, sm);
    if (n < 3) return false;
  }
  if (pixel) pixel_refine(sc, sm, n, inl, *A, *B, f);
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
  double var_s = rms * rms * (1.0 / f.ninl + dl * dl / f.sxx), var_b = rms * rms / f.sxx;
  if (f.pixel)
    var_s = std::max(f.caa + 2 * dl * f.cab + dl * dl * f.cbb, 1e-4 / f.ninl), var_b = f.cbb;
  out->sigma_d_px = std::sqrt(var_s) / nb;  // offset across the line = offset along s * cos
  out->sigma_theta = std::sqrt(var_b) / (1.0 + f.b * f.b);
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
  double A = 0, B = 0;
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
