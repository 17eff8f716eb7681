// The textbook Bowyer-Watson algorithm (Bowyer 1981, Watson 1981), one point at a time:
//
//   1. find the "bad" tets: every tet whose circumsphere contains the new point p;
//   2. find the boundary of the hole they make: the faces of bad tets whose tet on the
//      other side is not bad (the hole is star-shaped from p);
//   3. delete the bad tets;
//   4. join p to every boundary face: one new tet per face.
//
// Two details differ from the usual super-tetrahedron presentation, because they decide
// which tets appear near the hull and on degenerate input:
//
// * The hull is closed by a ghost vertex "at infinity" instead of a super-tet (whose
//   corners would add or remove tets near the hull). Every hull triangle a b c, counter-
//   clockwise seen from outside, is the face of a ghost tet (a, b, c, ghost). Its
//   "circumsphere" is the open half-space beyond a b c; on the plane of a b c it is the
//   limit of spheres through a b c, i.e. the circumsphere of the finite tet behind a b c.
// * Cospherical points (every cube of an integer grid) would make "inside the sphere"
//   ambiguous. insphere_sos breaks the ties by simulation of simplicity, ordering the
//   points by input index, so every test has a yes/no answer and the triangulation is
//   unique: the one Triangulation builds, whatever its insertion order.
#include "delaunay/bowyer_watson_reference.hpp"

#include <algorithm>
#include <map>
#include <set>

#include "core/error.hpp"
#include "delaunay/predicates.hpp"

namespace vseg {
namespace {

constexpr std::uint32_t kGhost = ~std::uint32_t(0);
using Tet = std::array<std::uint32_t, 4>;   // corners, orient3d > 0; the ghost only at corner 3
using Face = std::array<std::uint32_t, 3>;  // a face as its sorted vertex triple

// The face of t opposite corner f.
Face face_of(const Tet& t, int f) {
  Face key{};
  for (int k = 0, m = 0; k < 4; ++k)
    if (k != f) key[std::size_t(m++)] = t[std::size_t(k)];
  std::sort(key.begin(), key.end());
  return key;
}

class Reference {
 public:
  explicit Reference(const Points& points) {
    for (std::size_t i = 0; i < points.size(); ++i) xyz_.push_back({points.x[i], points.y[i], points.z[i]});
  }

  std::vector<Tet> run() {
    // Equal points: keep the first (smallest index) of each group.
    std::vector<std::uint32_t> order;
    std::set<std::array<double, 3>> seen;  // (-0 and +0 compare equal, as in Triangulation)
    for (std::uint32_t i = 0; i < xyz_.size(); ++i)
      if (seen.insert(xyz_[i]).second) order.push_back(i);
    start(order);
    for (std::uint32_t i : order)
      if (!in_start_[i]) insert(i);
    std::vector<Tet> out;
    for (Tet t : tets_) {
      if (t[3] == kGhost) continue;
      std::sort(t.begin(), t.end());
      out.push_back(t);
    }
    std::sort(out.begin(), out.end());
    return out;
  }

 private:
  const double* point(std::uint32_t i) const { return xyz_[i].data(); }

  void add(const Tet& t) {
    tets_.insert(t);
    for (int f = 0; f < 4; ++f) tets_of_face_[face_of(t, f)].push_back(t);
  }
  void remove(const Tet& t) {
    tets_.erase(t);
    for (int f = 0; f < 4; ++f) {
      auto it = tets_of_face_.find(face_of(t, f));
      std::erase(it->second, t);
      if (it->second.empty()) tets_of_face_.erase(it);
    }
  }
  // The tet on the other side of face f of t (every face has two tets: the ghost closes the hull).
  const Tet& across(const Tet& t, int f) const {
    const std::vector<Tet>& two = tets_of_face_.at(face_of(t, f));
    return two[0] == t ? two[1] : two[0];
  }

  // Is p inside the circumsphere of t?
  bool in_conflict(const Tet& t, std::uint32_t p) const {
    if (t[3] == kGhost) {  // the half-space beyond the hull triangle; on its plane, the tet behind it decides
      const double o = orient3d(point(t[0]), point(t[1]), point(t[2]), point(p));
      if (o != 0) return o > 0;
      return in_conflict(across(t, 3), p);
    }
    return insphere_sos(point(t[0]), point(t[1]), point(t[2]), point(t[3]), point(p), t[0], t[1], t[2], t[3], p) > 0;
  }

  // The first tet: the first four points (in input order) that are not coplanar, and its
  // four faces as hull triangles (ghost tets); its corners are marked in in_start_.
  void start(const std::vector<std::uint32_t>& order) {
    in_start_.assign(xyz_.size(), false);
    std::vector<std::uint32_t> v;  // chosen corners
    for (std::uint32_t i : order) {
      if (v.size() == 2 && collinear_exact(point(v[0]), point(v[1]), point(i))) continue;
      if (v.size() == 3 && orient3d(point(v[0]), point(v[1]), point(v[2]), point(i)) == 0) continue;
      v.push_back(i);  // (a second point always differs from the first: no duplicates left)
      if (v.size() == 4) break;
    }
    if (v.size() < 4) throw Error("delaunay reference: the points are coplanar: no 3-D triangulation");
    if (orient3d(point(v[0]), point(v[1]), point(v[2]), point(v[3])) < 0) std::swap(v[1], v[2]);
    const Tet t = {v[0], v[1], v[2], v[3]};
    add(t);
    for (int f = 0; f < 4; ++f) {
      // The hull triangle opposite corner f, counter-clockwise seen from outside: the
      // corner f is on its negative side.
      Face x{};
      for (int k = 0, m = 0; k < 4; ++k)
        if (k != f) x[std::size_t(m++)] = t[std::size_t(k)];
      if (orient3d(point(x[0]), point(x[1]), point(x[2]), point(t[std::size_t(f)])) > 0) std::swap(x[0], x[1]);
      add({x[0], x[1], x[2], kGhost});
    }
    for (std::uint32_t i : v) in_start_[i] = true;
  }

  void insert(std::uint32_t p) {
    // 1. The bad tets: all tets in conflict with p (by testing every one).
    std::vector<Tet> bad;
    for (const Tet& t : tets_)
      if (in_conflict(t, p)) bad.push_back(t);
    const std::set<Tet> is_bad(bad.begin(), bad.end());
    // 2. The boundary of the hole: faces of bad tets whose other tet is good. Corner f of
    // a bad tet t is on the same side of face f as p, so t with corner f replaced by p is
    // the new tet on that face, with t's orientation. (The ghost stays at corner 3: for
    // f == 3 it is the corner replaced, and the new tet is finite.)
    std::vector<Tet> fresh;
    for (const Tet& t : bad)
      for (int f = 0; f < 4; ++f)
        if (!is_bad.count(across(t, f))) {
          Tet n = t;
          n[std::size_t(f)] = p;
          fresh.push_back(n);
        }
    // 3. Delete the bad tets.
    for (const Tet& t : bad) remove(t);
    // 4. Fill the hole: p joined to each boundary face.
    for (const Tet& t : fresh) add(t);
  }

  std::vector<std::array<double, 3>> xyz_;
  std::vector<bool> in_start_;
  std::set<Tet> tets_;                          // every tet, finite and ghost
  std::map<Face, std::vector<Tet>> tets_of_face_;  // each face: its two tets
};

}  // namespace

std::vector<std::array<std::uint32_t, 4>> bowyer_watson_reference(const Points& points) {
  return Reference(points).run();
}

}  // namespace vseg
