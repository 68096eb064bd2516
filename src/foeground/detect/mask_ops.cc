#include "foeground/detect/mask_ops.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace foeground {

void DilateNearSetPixels(const cv::Mat& mask, const cv::Mat& kernel, cv::Mat* out) {
  if (mask.type() != CV_8UC1) throw std::invalid_argument("DilateNearSetPixels: 8-bit mask");
  if (kernel.cols % 2 == 0 || kernel.rows % 2 == 0) {
    throw std::invalid_argument("DilateNearSetPixels: odd-sized kernel");
  }
  out->create(mask.size(), CV_8UC1);
  out->setTo(0);
  const cv::Rect box = cv::boundingRect(mask);
  if (box.empty()) return;
  const int rx = kernel.cols / 2, ry = kernel.rows / 2;
  const cv::Rect roi = cv::Rect(box.x - rx, box.y - ry, box.width + 2 * rx, box.height + 2 * ry) &
                       cv::Rect(0, 0, mask.cols, mask.rows);
  // Inside roi the result is the whole frame's: OpenCV reads the pixels around a sub-matrix
  // from the full image, and those within reach of roi but outside it are 0 anyway.
  cv::Mat dst = (*out)(roi);
  cv::dilate(mask(roi), dst, kernel);
}

namespace {

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

// The runs of set pixels of each row of `box` (an 8-bit mask) into *runs, row by row, and where
// each row's runs begin (one entry more than rows).
void FindRuns(const cv::Mat& box, std::vector<PixelRun>* runs, std::vector<int>* row_begin) {
  runs->clear();
  row_begin->assign(box.rows + 1, 0);
  const int w = box.cols;
  for (int y = 0; y < box.rows; ++y) {
    (*row_begin)[y] = static_cast<int>(runs->size());
    const unsigned char* row = box.ptr<unsigned char>(y);
    int x = 0;
    while (x < w) {
      // Skip background eight bytes at a time: the masks are mostly empty.
      while (x + 8 <= w) {
        std::uint64_t word;
        std::memcpy(&word, row + x, 8);
        if (word != 0) break;
        x += 8;
      }
      while (x < w && row[x] == 0) ++x;
      if (x >= w) break;
      const int x0 = x;
      while (x + 8 <= w) {
        std::uint64_t word;
        std::memcpy(&word, row + x, 8);
        // All eight bytes set: no zero byte (the classic has-zero-byte test).
        if (((word - 0x0101010101010101ull) & ~word & 0x8080808080808080ull) != 0) break;
        x += 8;
      }
      while (x < w && row[x] != 0) ++x;
      runs->push_back({y, x0, x - 1});
    }
  }
  (*row_begin)[box.rows] = static_cast<int>(runs->size());
}

// Calls touch(i, k) for every run i and every run k of the row above that touches it: shares a
// column (reach 0, 4-connectivity) or lies within one column of it (reach 1, 8-connectivity).
template <typename Touch>
void ForTouchingRuns(const std::vector<PixelRun>& runs, const std::vector<int>& row_begin,
                     int reach, Touch touch) {
  const int rows = static_cast<int>(row_begin.size()) - 1;
  for (int y = 1; y < rows; ++y) {
    int j = row_begin[y - 1];
    const int j_end = row_begin[y];
    for (int i = row_begin[y]; i < row_begin[y + 1]; ++i) {
      // Runs above that end left of this run's reach cannot touch it nor any later run.
      while (j < j_end && runs[j].x1 < runs[i].x0 - reach) ++j;
      for (int k = j; k < j_end && runs[k].x0 <= runs[i].x1 + reach; ++k) touch(i, k);
    }
  }
}

// LabelComponentsInBox's labelling of `box` (the mask's box) into out->labels / stats /
// centroids / count; false, with none of those written, when the box has no background pixel.
bool LabelRuns(const cv::Mat& box, BoxedComponents* out) {
  std::vector<PixelRun>& runs = out->runs;
  FindRuns(box, &runs, &out->row_begin);
  const int w = box.cols, h = box.rows;
  std::int64_t set_pixels = 0;
  for (const PixelRun& r : runs) set_pixels += r.x1 - r.x0 + 1;
  if (set_pixels == static_cast<std::int64_t>(w) * h) return false;
  // Union-find: a run joins every run of the row above within one column of it (8-connected).
  // The root of a set is its run that comes first in OpenCV's block order.
  const int n = static_cast<int>(runs.size());
  std::vector<int>& parent = out->parent;
  parent.resize(n);
  for (int i = 0; i < n; ++i) parent[i] = i;
  auto block_key = [&](int i) {
    return static_cast<std::int64_t>(runs[i].y / 2) * w + runs[i].x0 / 2;
  };
  auto unite = [&](int a, int b) {
    a = Find(parent, a);
    b = Find(parent, b);
    if (a == b) return;
    if (block_key(b) < block_key(a) || (block_key(b) == block_key(a) && b < a)) std::swap(a, b);
    parent[b] = a;
  };
  const std::vector<int>& row_begin = out->row_begin;
  ForTouchingRuns(runs, row_begin, 1, unite);
  // Labels in block order of the roots (each root is its set's first run in that order).
  std::vector<int>& order = out->order;
  order.clear();
  for (int i = 0; i < n; ++i) {
    if (Find(parent, i) == i) order.push_back(i);
  }
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const std::int64_t ka = block_key(a), kb = block_key(b);
    return ka != kb ? ka < kb : a < b;
  });
  const int count = static_cast<int>(order.size()) + 1;
  // parent[root] := -label. Then, in run order, each run's parent becomes -(its label): a run
  // met later on the way to a root reads its label there as from the root itself.
  for (int l = 0; l < static_cast<int>(order.size()); ++l) parent[order[l]] = -(l + 1);
  for (int i = 0; i < n; ++i) {
    int r = i;
    while (parent[r] >= 0) r = parent[r];
    parent[i] = parent[r];
  }
  // Labels image, statistics (OpenCV's: left, top, width, height, area; centroids from integer
  // sums of the coordinates divided by the area).
  std::vector<BoxedComponents::Sums>& sums = out->sums;
  sums.assign(count, BoxedComponents::Sums{w, h, -1, -1, 0, 0, 0});
  for (int y = 0; y < h; ++y) {
    int* l = out->labels.ptr<int>(y);
    std::fill(l, l + w, 0);
    int bg_first = 0;  // the row's first and last background columns
    int bg_last = w - 1;
    for (int i = row_begin[y]; i < row_begin[y + 1]; ++i) {
      const PixelRun& r = runs[i];
      const int c = -parent[i];
      std::fill(l + r.x0, l + r.x1 + 1, c);
      BoxedComponents::Sums& m = sums[c];
      const std::int64_t len = r.x1 - r.x0 + 1;
      m.left = std::min(m.left, r.x0);
      m.right = std::max(m.right, r.x1);
      m.top = std::min(m.top, y);
      m.bottom = std::max(m.bottom, y);
      m.area += len;
      m.sum_x += (static_cast<std::int64_t>(r.x0) + r.x1) * len / 2;  // x0 + ... + x1
      m.sum_y += static_cast<std::int64_t>(y) * len;
      if (r.x0 == bg_first) bg_first = r.x1 + 1;
    }
    for (int i = row_begin[y + 1] - 1; i >= row_begin[y] && runs[i].x1 == bg_last; --i) {
      bg_last = runs[i].x0 - 1;
    }
    if (bg_first <= bg_last) {  // the row has background
      BoxedComponents::Sums& m = sums[0];
      m.left = std::min(m.left, bg_first);
      m.right = std::max(m.right, bg_last);
      m.top = std::min(m.top, y);
      m.bottom = std::max(m.bottom, y);
    }
  }
  // The background's area and sums: the box's less the components'.
  BoxedComponents::Sums& bg = sums[0];
  bg.area = static_cast<std::int64_t>(w) * h - set_pixels;
  bg.sum_x = static_cast<std::int64_t>(h) * w * (w - 1) / 2;
  bg.sum_y = static_cast<std::int64_t>(w) * h * (h - 1) / 2;
  for (int c = 1; c < count; ++c) {
    bg.sum_x -= sums[c].sum_x;
    bg.sum_y -= sums[c].sum_y;
  }
  out->stats.create(count, cv::CC_STAT_MAX, CV_32S);
  out->centroids.create(count, 2, CV_64F);
  for (int c = 0; c < count; ++c) {
    const BoxedComponents::Sums& m = sums[c];
    int* st = out->stats.ptr<int>(c);
    st[cv::CC_STAT_LEFT] = m.left;
    st[cv::CC_STAT_TOP] = m.top;
    st[cv::CC_STAT_WIDTH] = m.right - m.left + 1;
    st[cv::CC_STAT_HEIGHT] = m.bottom - m.top + 1;
    st[cv::CC_STAT_AREA] = static_cast<int>(m.area);
    double* centroid = out->centroids.ptr<double>(c);
    const double area = static_cast<double>(m.area);
    centroid[0] = static_cast<double>(m.sum_x) / area;
    centroid[1] = static_cast<double>(m.sum_y) / area;
  }
  out->count = count;
  return true;
}

}  // namespace

void LabelComponentsInBox(const cv::Mat& mask, BoxedComponents* out) {
  if (mask.type() != CV_8UC1) throw std::invalid_argument("LabelComponentsInBox: 8-bit mask");
  cv::Rect box = cv::boundingRect(mask);
  if (box.empty()) {
    out->box = cv::Rect();
    out->count = 1;
    out->stats = cv::Mat::zeros(1, 5, CV_32S);
    out->labels.release();
    return;
  }
  box = cv::Rect(cv::Point(box.x & ~1, box.y & ~1), box.br());
  out->box = box;
  // Labels go into a buffer of the mask's size, kept from call to call: the box's size changes
  // every frame, and a fresh buffer for it would be page-faulted in each time.
  if (out->storage.rows < mask.rows || out->storage.cols < mask.cols) {
    out->storage.create(mask.size(), CV_32S);
  }
  out->labels = out->storage(cv::Rect(0, 0, box.width, box.height));
  if (!LabelRuns(mask(box), out)) {
    out->count = cv::connectedComponentsWithStats(mask(box), out->labels, out->stats,
                                                  out->centroids, 8, CV_32S);
  }
  // The components' rows only: row 0 (the background) may hold OpenCV's "no pixel" values
  // (INT_MAX for left / top when the box has no background pixel), which must stay as they are.
  for (int c = 1; c < out->count; ++c) {
    out->stats.at<int>(c, cv::CC_STAT_LEFT) += box.x;
    out->stats.at<int>(c, cv::CC_STAT_TOP) += box.y;
  }
}

void FillHoles(cv::Mat* mask, FillHolesScratch* scratch) {
  if (mask->type() != CV_8UC1) throw std::invalid_argument("FillHoles: 8-bit mask");
  const cv::Rect box = cv::boundingRect(*mask);
  if (box.empty()) return;
  // The background's runs in the box, 4-connected across rows: a set of them that touches the
  // box's edge reaches the outside (all background, as the box holds every set pixel, and the
  // image's own edge counts as outside); any other set is a hole.
  cv::Mat target = (*mask)(box);
  FindRuns(target, &scratch->runs, &scratch->row_begin);
  const std::vector<PixelRun>& set = scratch->runs;
  const std::vector<int>& set_begin = scratch->row_begin;
  std::vector<PixelRun>& bg = scratch->background;
  std::vector<int>& bg_begin = scratch->background_begin;
  bg.clear();
  bg_begin.assign(box.height + 1, 0);
  const int w = box.width, h = box.height;
  for (int y = 0; y < h; ++y) {
    bg_begin[y] = static_cast<int>(bg.size());
    int x = 0;
    for (int i = set_begin[y]; i < set_begin[y + 1]; ++i) {
      if (set[i].x0 > x) bg.push_back({y, x, set[i].x0 - 1});
      x = set[i].x1 + 1;
    }
    if (x < w) bg.push_back({y, x, w - 1});
  }
  bg_begin[h] = static_cast<int>(bg.size());
  const int n = static_cast<int>(bg.size());
  std::vector<int>& parent = scratch->parent;
  std::vector<char>& outside = scratch->outside;
  parent.resize(n);
  outside.resize(n);
  for (int i = 0; i < n; ++i) {
    parent[i] = i;
    outside[i] = bg[i].y == 0 || bg[i].y == h - 1 || bg[i].x0 == 0 || bg[i].x1 == w - 1;
  }
  ForTouchingRuns(bg, bg_begin, 0, [&](int i, int k) {
    const int a = Find(parent, i), b = Find(parent, k);
    if (a == b) return;
    parent[b] = a;
    outside[a] = outside[a] || outside[b];
  });
  for (int i = 0; i < n; ++i) {
    if (outside[Find(parent, i)]) continue;
    unsigned char* row = target.ptr<unsigned char>(bg[i].y);
    std::fill(row + bg[i].x0, row + bg[i].x1 + 1, 255);
  }
}

}  // namespace foeground
