// Lab 02, your file (labs/02-bowyer-watson/README.md). Use vseg::orient3d and vseg::insphere
// (delaunay/predicates.hpp); std containers as you like.
#include <map>
#include <vector>

#include "common/lab.hpp"
#include "delaunay/predicates.hpp"
#include "lab.hpp"

namespace lab02 {

// Suggested plan:
//  1. super tetrahedron: four points far outside the bounding box (centre +/- 1e6 times its
//     size along the directions (1,1,1), (1,-1,-1), (-1,1,-1), (-1,-1,1)), as vertices
//     n .. n+3 after the input points; keep every tet positively oriented (orient3d > 0).
//  2. per point p: cavity = live tets t with insphere(t, p) > 0; count each cavity face in a
//     map from its sorted vertex triple; faces counted once are the boundary; the new tet of
//     face i of tet t is t with corner i replaced by p (that keeps the orientation).
//  3. drop tets with a super vertex, sort each tet's corners, sort the list.
std::vector<Tet> delaunay_naive(const vseg::Points& points) {
  (void)points;
  throw lab::NotImplemented("delaunay_naive");
}

// Suggested data: per tet 4 corners and 4 neighbours (the tet across the face opposite each
// corner, or NONE outside the super tetrahedron), a live flag.
//  locate: from the last created tet, repeat: pick a face i (start at a random one) with
//          orient3d(tet with corner i replaced by p) < 0 and step to the neighbour across it;
//          stop when there is none (p is in the tet). Count steps in stats->walk_steps.
//  cavity: breadth-first from that tet over neighbours with insphere > 0.
//  fill:   one new tet per boundary face; its neighbour across that face is the outside tet
//          (and that tet's link back is updated); the new tets' other faces all contain p:
//          match them through the edge of the boundary face they contain. Reuse the cavity's
//          slots for the new tets; a cavity can have more tets than boundary faces, so free
//          the slots left over.
std::vector<Tet> delaunay_walk(const vseg::Points& points, const std::vector<std::uint32_t>* order, WalkStats* stats) {
  (void)points, (void)order, (void)stats;
  throw lab::NotImplemented("delaunay_walk");
}

}  // namespace lab02
