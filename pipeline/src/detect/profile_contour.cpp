// Shape measures of the profile's facial contour (profile.cpp), on points given in the face's
// own frame: x = anterior (towards the nose), y = down. In that frame a left and a right profile
// are the same curve, and a turn towards posterior while walking down (the chin's lower corner)
// is a positive turn.
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "internal.h"

namespace headbooth::pipeline::detect::internal {

double contourTurn(const std::vector<Eigen::Vector2d>& q, int i, int k) {
    const int n = static_cast<int>(q.size());
    if (i - k < 0 || i + k >= n) return 0;
    const Eigen::Vector2d u = q[i] - q[i - k], v = q[i + k] - q[i];
    return std::atan2(u.x() * v.y() - u.y() * v.x(), u.dot(v));
}

std::vector<double> hullDepth(const std::vector<Eigen::Vector2d>& q, int i0, int i1) {
    std::vector<double> depth(q.size(), 0.0);
    i0 = std::max(0, i0);
    i1 = std::min<int>(i1, static_cast<int>(q.size()) - 1);
    if (i1 - i0 < 2) return depth;
    // The hull's front side only: two points far behind the stretch, at its top and bottom,
    // take the back side (a point deep behind the chord of a short stretch — the nasion below
    // a receding forehead — would otherwise be a hull vertex of its own).
    std::vector<cv::Point2f> pts;
    float minA = 1e30f, minY = 1e30f, maxY = -1e30f;
    for (int i = i0; i <= i1; ++i) {
        pts.emplace_back(static_cast<float>(q[i].x()), static_cast<float>(q[i].y()));
        minA = std::min(minA, pts.back().x);
        minY = std::min(minY, pts.back().y), maxY = std::max(maxY, pts.back().y);
    }
    const int real = static_cast<int>(pts.size());
    const float far = minA - 10.f * (maxY - minY + 1.f);
    pts.emplace_back(far, minY);
    pts.emplace_back(far, maxY);
    std::vector<int> all, hull;
    cv::convexHull(pts, all, false, false);
    for (int h : all)
        if (h < real) hull.push_back(h);
    std::sort(hull.begin(), hull.end());
    for (std::size_t h = 0; h + 1 < hull.size(); ++h) {
        const int a = hull[h] + i0, b = hull[h + 1] + i0;
        const Eigen::Vector2d d = q[b] - q[a];
        const double len = d.norm();
        if (b - a < 2 || len <= 0) continue;
        const Eigen::Vector2d nrm(-d.y() / len, d.x() / len);
        for (int j = a + 1; j < b; ++j) depth[j] = std::abs((q[j] - q[a]).dot(nrm));
    }
    return depth;
}

int contourBulge(const std::vector<Eigen::Vector2d>& q, int i0, int i1) {
    if (i0 < 0 || i1 >= static_cast<int>(q.size()) || i1 <= i0) return -1;
    const Eigen::Vector2d d = q[i1] - q[i0];
    const double len = d.norm();
    if (len <= 0) return -1;
    // Walking down from i0 to i1, anterior is to the left of the chord in the (a, y) frame.
    const Eigen::Vector2d out(d.y() / len, -d.x() / len);
    int best = i0;
    double bestV = -1e300;
    for (int i = i0; i <= i1; ++i) {
        const double v = (q[i] - q[i0]).dot(out);
        if (v > bestV) bestV = v, best = i;
    }
    return best;
}

}  // namespace headbooth::pipeline::detect::internal
