// Gmsh .msh, ASCII: write 4.1 (default) or 2.2; read 4.1 and 2.2.
//
// Written layout, 4.1:
//   $MeshFormat 4.1 0 8; $PhysicalNames (one per label, see below); $Entities with one
//   volume (tets) or surface (triangles) entity per label, entity tag 1..#labels in
//   ascending label order, its bounding box, one physical tag and no bounding entities;
//   $Nodes: one block on entity 1 holding every point, node tag = index + 1;
//   $Elements: one block per entity, element type 4 (4-node tet) or 2 (3-node triangle),
//   element tag = index + 1, so sorting by tag restores the mesh's element order.
// 2.2: $Nodes "tag x y z", $Elements "tag type 2 physical elementary nodes...".
//
// Labels and physical tags: a label L >= 1 gets physical tag L ("physical tag = region
// label"). Gmsh physical tags must be positive, so each label <= 0 gets a tag above the
// largest positive label (in ascending label order). Every physical group is named
// "region_<L>" (tets) or "face_label_<L>" (triangles) and the reader takes the label from
// such a name, so labels round-trip exactly, including 0 and negatives. Physical groups
// with other names (files from Gmsh itself) give label = physical tag. A mesh without
// labels is written without physical groups and reads back without labels.
//
// Reading: nodes in file order become the points (all of them, even unreferenced ones);
// tets are element types 4 and 11 (the 10-node tet's first four nodes are its corners),
// triangles types 2 and 9; other known element types are skipped; unknown sections
// are skipped. Binary .msh files get "unsupported variant".
#include <algorithm>
#include <climits>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "io/mesh_io_detail.hpp"

namespace vseg::meshio {

namespace {

// Label <-> physical tag assignment for writing.
struct LabelTags {
  std::vector<std::int32_t> labels;  // sorted unique labels
  std::vector<std::int64_t> tags;    // physical tag of labels[i]
  std::size_t index_of(std::int32_t l) const {
    return std::size_t(std::lower_bound(labels.begin(), labels.end(), l) - labels.begin());
  }
};

LabelTags assign_tags(const std::vector<std::int32_t>& label) {
  LabelTags t;
  t.labels = label;
  std::sort(t.labels.begin(), t.labels.end());
  t.labels.erase(std::unique(t.labels.begin(), t.labels.end()), t.labels.end());
  std::int64_t next = 1;
  for (std::int32_t l : t.labels) next = std::max<std::int64_t>(next, std::int64_t(l) + 1);
  for (std::int32_t l : t.labels) t.tags.push_back(l >= 1 ? std::int64_t(l) : next++);
  return t;
}

struct MshCells {
  const Points* points;
  const std::vector<std::uint32_t>* conn;
  const std::vector<std::int32_t>* label;  // may be empty
  int k, dim, type;
  const char* prefix;  // physical name prefix
};

void write_msh_cells(const std::string& path, const MshCells& c, int version) {
  if (version != 41 && version != 22)
    fail(path, "cannot write: unsupported .msh version " + std::to_string(version) + " (use 41 or 22)");
  const Points& p = *c.points;
  const std::size_t nv = p.size(), nc = c.conn->size() / std::size_t(c.k);
  const bool labelled = !c.label->empty();
  LabelTags lt = labelled ? assign_tags(*c.label) : LabelTags{{0}, {0}};
  const std::size_t ne = lt.labels.size();  // entities
  // element ids per entity, in mesh order
  std::vector<std::uint32_t> ent_of(nc, 0);
  std::vector<std::size_t> ent_count(ne, 0);
  if (labelled)
    for (std::size_t e = 0; e < nc; ++e) ent_of[e] = std::uint32_t(lt.index_of((*c.label)[e]));
  for (std::size_t e = 0; e < nc; ++e) ++ent_count[ent_of[e]];

  AtomicFile f(path);
  OutBuffer o(f);
  o.put(version == 41 ? "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n" : "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n");
  if (labelled) {
    o.put("$PhysicalNames\n");
    o.num(std::uint64_t(ne));
    o.put('\n');
    for (std::size_t i = 0; i < ne; ++i) {
      o.num(std::int32_t(c.dim)), o.put(' '), o.num(lt.tags[i]), o.put(" \""), o.put(c.prefix);
      o.num(lt.labels[i]), o.put("\"\n");
    }
    o.put("$EndPhysicalNames\n");
  }
  if (version == 41) {
    // bounding box of each entity
    std::vector<double> bb(ne * 6);
    for (std::size_t i = 0; i < ne; ++i) {
      bb[6 * i + 0] = bb[6 * i + 1] = bb[6 * i + 2] = 1e300;
      bb[6 * i + 3] = bb[6 * i + 4] = bb[6 * i + 5] = -1e300;
    }
    for (std::size_t e = 0; e < nc; ++e) {
      double* b = &bb[6 * ent_of[e]];
      for (int j = 0; j < c.k; ++j) {
        std::uint32_t v = (*c.conn)[std::size_t(c.k) * e + j];
        b[0] = std::min(b[0], p.x[v]), b[1] = std::min(b[1], p.y[v]), b[2] = std::min(b[2], p.z[v]);
        b[3] = std::max(b[3], p.x[v]), b[4] = std::max(b[4], p.y[v]), b[5] = std::max(b[5], p.z[v]);
      }
    }
    for (std::size_t i = 0; i < ne; ++i)
      if (ent_count[i] == 0) std::fill(&bb[6 * i], &bb[6 * i + 6], 0.0);
    o.put("$Entities\n0 0 ");
    o.put(c.dim == 2 ? "" : "0 ");
    o.num(std::uint64_t(ne));
    o.put(c.dim == 2 ? " 0\n" : "\n");
    for (std::size_t i = 0; i < ne; ++i) {
      o.num(std::uint64_t(i + 1));
      for (int j = 0; j < 6; ++j) o.put(' '), o.num(bb[6 * i + j]);
      if (labelled) o.put(" 1 "), o.num(lt.tags[i]), o.put(" 0\n");
      else o.put(" 0 0\n");
    }
    o.put("$EndEntities\n$Nodes\n1 ");
    o.num(std::uint64_t(nv)), o.put(nv ? " 1 " : " 0 "), o.num(std::uint64_t(nv)), o.put('\n');
    o.num(std::int32_t(c.dim)), o.put(" 1 0 "), o.num(std::uint64_t(nv)), o.put('\n');
    for (std::size_t v = 0; v < nv; ++v) o.num(std::uint64_t(v + 1)), o.put('\n');
    for (std::size_t v = 0; v < nv; ++v) o.num(p.x[v]), o.put(' '), o.num(p.y[v]), o.put(' '), o.num(p.z[v]), o.put('\n');
    o.put("$EndNodes\n$Elements\n");
    std::size_t nblocks = 0;
    for (std::size_t i = 0; i < ne; ++i) nblocks += ent_count[i] > 0;
    o.num(std::uint64_t(nblocks)), o.put(' '), o.num(std::uint64_t(nc)), o.put(nc ? " 1 " : " 0 ");
    o.num(std::uint64_t(nc)), o.put('\n');
    // elements grouped by entity: counting sort keeps mesh order inside a block
    std::vector<std::size_t> start(ne + 1, 0);
    for (std::size_t i = 0; i < ne; ++i) start[i + 1] = start[i] + ent_count[i];
    std::vector<std::uint32_t> order(nc);
    {
      std::vector<std::size_t> fill(start.begin(), start.end() - 1);
      for (std::size_t e = 0; e < nc; ++e) order[fill[ent_of[e]]++] = std::uint32_t(e);
    }
    for (std::size_t i = 0; i < ne; ++i) {
      if (ent_count[i] == 0) continue;
      o.num(std::int32_t(c.dim)), o.put(' '), o.num(std::uint64_t(i + 1)), o.put(' '), o.num(std::int32_t(c.type));
      o.put(' '), o.num(std::uint64_t(ent_count[i])), o.put('\n');
      for (std::size_t q = start[i]; q < start[i + 1]; ++q) {
        std::uint32_t e = order[q];
        o.num(std::uint64_t(e) + 1);
        for (int j = 0; j < c.k; ++j) o.put(' '), o.num(std::uint64_t((*c.conn)[std::size_t(c.k) * e + j]) + 1);
        o.put('\n');
      }
    }
    o.put("$EndElements\n");
  } else {
    o.put("$Nodes\n");
    o.num(std::uint64_t(nv)), o.put('\n');
    for (std::size_t v = 0; v < nv; ++v) {
      o.num(std::uint64_t(v + 1)), o.put(' ');
      o.num(p.x[v]), o.put(' '), o.num(p.y[v]), o.put(' '), o.num(p.z[v]), o.put('\n');
    }
    o.put("$EndNodes\n$Elements\n");
    o.num(std::uint64_t(nc)), o.put('\n');
    for (std::size_t e = 0; e < nc; ++e) {
      o.num(std::uint64_t(e + 1)), o.put(' '), o.num(std::int32_t(c.type)), o.put(" 2 ");
      o.num(labelled ? lt.tags[ent_of[e]] : std::int64_t(0)), o.put(' '), o.num(std::uint64_t(ent_of[e] + 1));
      for (int j = 0; j < c.k; ++j) o.put(' '), o.num(std::uint64_t((*c.conn)[std::size_t(c.k) * e + j]) + 1);
      o.put('\n');
    }
    o.put("$EndElements\n");
  }
  o.commit();
}

// ---- reading --------------------------------------------------------------------------------

// Nodes per element for the Gmsh element types a reader may meet (0 = unknown).
int nodes_of_type(long long t) {
  static const int n[] = {0, 2, 3, 4, 4, 8, 6, 5, 3, 6, 9, 10, 27, 18, 14, 1, 8, 20, 15, 13,
                          9, 10, 12, 15, 15, 21, 4, 5, 6, 20, 35, 56};
  if (t >= 1 && t < (long long)(sizeof n / sizeof n[0])) return n[t];
  if (t == 92) return 64;
  if (t == 93) return 125;
  return 0;
}

struct RawElements {
  std::vector<long long> tag;         // element tag, per element
  std::vector<long long> nodes;       // k node tags per element
  std::vector<long long> phys;        // physical tag, 0 = none
};

struct MshFile {
  std::vector<double> x, y, z;
  std::vector<long long> node_tag;
  RawElements tets, tris;
  std::map<std::pair<int, long long>, std::string> phys_name;  // (dim, tag) -> name
};

// Skips to the end marker of section `name`.
void skip_section(TextCursor& in, std::string_view name) {
  std::string end = "$End" + std::string(name);
  for (;;) {
    auto t = in.next_token();
    if (t.empty()) fail(in.path(), "truncated file (missing " + end + ")");
    if (t == end) return;
  }
}

void expect_end(TextCursor& in, std::string_view name) {
  std::string end = "$End" + std::string(name);
  auto t = in.next_token();
  if (t != end)
    fail(in.path(), "line " + std::to_string(in.line()) + ": expected " + end + ", found '" +
                        std::string(t.empty() ? "end of file" : t) + "'");
}

void read_node(TextCursor& in, MshFile& m) {
  m.x.push_back(in.finite_real("node x"));
  m.y.push_back(in.finite_real("node y"));
  m.z.push_back(in.finite_real("node z"));
}

void add_element(TextCursor& in, MshFile& m, long long etag, long long type, long long phys) {
  int k = nodes_of_type(type);
  if (k == 0)
    fail(in.path(), "line " + std::to_string(in.line()) + ": element " + std::to_string(etag) +
                        " has unsupported element type " + std::to_string(type));
  RawElements* dst = (type == 4 || type == 11) ? &m.tets : (type == 2 || type == 9) ? &m.tris : nullptr;
  int keep = dst == &m.tets ? 4 : 3;
  for (int j = 0; j < k; ++j) {
    long long nt = in.integer("element node tag");
    if (dst && j < keep) dst->nodes.push_back(nt);
  }
  if (dst) {
    dst->tag.push_back(etag);
    dst->phys.push_back(phys);
  }
}

MshFile parse_msh(const std::string& path) {
  std::string text = read_file_text(path);
  TextCursor in(path, text);
  MshFile m;
  int major = 0;
  bool seen_format = false;
  std::map<std::pair<int, long long>, long long> entity_phys;  // 4.1: (dim, entity) -> first physical tag
  for (;;) {
    auto sec = in.next_token();
    if (sec.empty()) break;
    if (sec.size() < 2 || sec[0] != '$')
      fail(path, "line " + std::to_string(in.line()) + ": expected a $Section, found '" + std::string(sec.substr(0, 40)) + "'");
    std::string_view name = sec.substr(1);
    if (!seen_format && name != "MeshFormat") fail(path, "not a Gmsh .msh file (does not start with $MeshFormat)");
    if (name == "MeshFormat") {
      auto ver = in.token("version");
      auto ft = in.integer("file type");
      in.integer("data size");
      if (ver == "4.1") major = 4;
      else if (ver.substr(0, 2) == "2.") major = 2;
      else fail(path, "unsupported .msh version " + std::string(ver) + " (readable: 4.1, 2.2)");
      if (ft != 0) fail(path, "unsupported variant: binary .msh (file type " + std::to_string(ft) + "); save as ASCII");
      seen_format = true;
      expect_end(in, name);
    } else if (name == "PhysicalNames") {
      std::uint64_t n = in.count("number of physical names");
      for (std::uint64_t i = 0; i < n; ++i) {
        int dim = int(in.integer("physical dimension"));
        long long tag = in.integer("physical tag");
        // quoted name, possibly with spaces
        in.skip_space();
        std::string_view s = in.text();
        std::size_t p = in.pos();
        std::string nm;
        if (p < s.size() && s[p] == '"') {
          std::size_t q = s.find('"', p + 1);
          if (q == std::string_view::npos) fail(path, "truncated file (unterminated physical name)");
          nm = std::string(s.substr(p + 1, q - p - 1));
          in.seek(q + 1);
        } else {
          nm = std::string(in.token("physical name"));
        }
        m.phys_name[{dim, tag}] = nm;
      }
      expect_end(in, name);
    } else if (name == "Entities" && major == 4) {
      std::uint64_t cnt[4];
      for (auto& c : cnt) c = in.count("number of entities");
      for (int dim = 0; dim < 4; ++dim) {
        for (std::uint64_t i = 0; i < cnt[dim]; ++i) {
          long long tag = in.integer("entity tag");
          for (int j = 0; j < (dim == 0 ? 3 : 6); ++j) in.real("entity bounding box");
          std::uint64_t np = in.count("number of physical tags");
          for (std::uint64_t j = 0; j < np; ++j) {
            long long ph = in.integer("physical tag");
            if (j == 0) entity_phys[{dim, tag}] = ph;
          }
          if (dim > 0) {
            std::uint64_t nb = in.count("number of bounding entities");
            for (std::uint64_t j = 0; j < nb; ++j) in.integer("bounding entity tag");
          }
        }
      }
      expect_end(in, name);
    } else if (name == "Nodes") {
      if (major == 4) {
        std::uint64_t nblocks = in.count("number of node blocks");
        std::uint64_t nn = in.count("number of nodes");
        in.integer("min node tag");
        in.integer("max node tag");
        in.require_room(nn, 8, "nodes");  // "t\nx y z\n"
        m.x.reserve(nn), m.y.reserve(nn), m.z.reserve(nn), m.node_tag.reserve(nn);
        for (std::uint64_t b = 0; b < nblocks; ++b) {
          long long edim = in.integer("entity dimension");
          in.integer("entity tag");
          long long parametric = in.integer("parametric flag");
          std::uint64_t k = in.count("number of nodes in block");
          for (std::uint64_t i = 0; i < k; ++i) m.node_tag.push_back(in.integer("node tag"));
          for (std::uint64_t i = 0; i < k; ++i) {
            read_node(in, m);
            if (parametric)
              for (long long j = 0; j < edim; ++j) in.real("node parametric coordinate");
          }
        }
        if (m.node_tag.size() != nn)
          fail(path, "$Nodes declares " + std::to_string(nn) + " nodes but its blocks hold " +
                         std::to_string(m.node_tag.size()));
      } else {
        std::uint64_t nn = in.count("number of nodes");
        in.require_room(nn, 8, "nodes");
        for (std::uint64_t i = 0; i < nn; ++i) {
          m.node_tag.push_back(in.integer("node tag"));
          read_node(in, m);
        }
      }
      expect_end(in, name);
    } else if (name == "Elements") {
      if (major == 4) {
        std::uint64_t nblocks = in.count("number of element blocks");
        in.count("number of elements", ~0ull >> 1);
        in.integer("min element tag");
        in.integer("max element tag");
        for (std::uint64_t b = 0; b < nblocks; ++b) {
          int edim = int(in.integer("entity dimension"));
          long long etag = in.integer("entity tag");
          long long type = in.integer("element type");
          std::uint64_t k = in.count("number of elements in block");
          auto it = entity_phys.find({edim, etag});
          long long phys = it == entity_phys.end() ? 0 : it->second;
          for (std::uint64_t i = 0; i < k; ++i) add_element(in, m, in.integer("element tag"), type, phys);
        }
      } else {
        std::uint64_t ne = in.count("number of elements");
        for (std::uint64_t i = 0; i < ne; ++i) {
          long long etag = in.integer("element tag");
          long long type = in.integer("element type");
          std::uint64_t ntags = in.count("number of element tags", 1000);
          long long phys = 0;
          for (std::uint64_t j = 0; j < ntags; ++j) {
            long long t = in.integer("element tag value");
            if (j == 0) phys = t;
          }
          add_element(in, m, etag, type, phys);
        }
      }
      expect_end(in, name);
    } else {
      skip_section(in, name);
    }
  }
  if (!seen_format) fail(path, "not a Gmsh .msh file (empty)");
  return m;
}

// Converts node tags to point indices and orders elements by element tag.
void resolve(const std::string& path, const MshFile& m, const RawElements& raw, int k, const char* what, int dim,
             const char* prefix, std::vector<std::uint32_t>& conn, std::vector<std::int32_t>& label) {
  const std::size_t nn = m.node_tag.size(), ne = raw.tag.size();
  // node tag -> index: dense table when tags are compact, else sorted pairs
  long long lo = 0, hi = -1;
  if (nn) {
    lo = *std::min_element(m.node_tag.begin(), m.node_tag.end());
    hi = *std::max_element(m.node_tag.begin(), m.node_tag.end());
  }
  const bool dense = nn && (hi - lo) < (long long)(4 * nn + 1024);
  std::vector<std::uint32_t> table;
  std::vector<std::pair<long long, std::uint32_t>> sorted;
  if (dense) {
    table.assign(std::size_t(hi - lo + 1), 0xffffffffu);
    for (std::size_t i = 0; i < nn; ++i) table[std::size_t(m.node_tag[i] - lo)] = std::uint32_t(i);
  } else {
    sorted.resize(nn);
    for (std::size_t i = 0; i < nn; ++i) sorted[i] = {m.node_tag[i], std::uint32_t(i)};
    std::sort(sorted.begin(), sorted.end());
  }
  auto lookup = [&](long long t, long long etag) -> std::uint32_t {
    std::uint32_t r = 0xffffffffu;
    if (dense) {
      if (t >= lo && t <= hi) r = table[std::size_t(t - lo)];
    } else {
      auto it = std::lower_bound(sorted.begin(), sorted.end(), std::make_pair(t, std::uint32_t(0)));
      if (it != sorted.end() && it->first == t) r = it->second;
    }
    if (r == 0xffffffffu)
      fail(path, std::string(what) + " " + std::to_string(etag) + ": node tag " + std::to_string(t) +
                     " is not defined in $Nodes");
    return r;
  };
  std::vector<std::uint32_t> order(ne);
  for (std::size_t i = 0; i < ne; ++i) order[i] = std::uint32_t(i);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return raw.tag[a] < raw.tag[b]; });
  conn.resize(ne * std::size_t(k));
  bool any_phys = false;
  for (long long ph : raw.phys) any_phys |= ph != 0;
  if (any_phys) label.resize(ne);
  // physical tag -> label
  auto label_of = [&](long long ph) -> std::int32_t {
    if (ph == 0) return 0;
    auto it = m.phys_name.find({dim, ph});
    if (it != m.phys_name.end() && it->second.rfind(prefix, 0) == 0) {
      long long v;
      if (TextCursor::parse_int(std::string_view(it->second).substr(std::strlen(prefix)), v) && v >= INT32_MIN &&
          v <= INT32_MAX)
        return std::int32_t(v);
    }
    if (ph < INT32_MIN || ph > INT32_MAX) fail(path, "physical tag " + std::to_string(ph) + " does not fit a 32-bit label");
    return std::int32_t(ph);
  };
  for (std::size_t q = 0; q < ne; ++q) {
    std::uint32_t e = order[q];
    for (int j = 0; j < k; ++j) conn[std::size_t(k) * q + j] = lookup(raw.nodes[std::size_t(k) * e + j], raw.tag[e]);
    if (any_phys) label[q] = label_of(raw.phys[e]);
  }
}

Points points_of(const MshFile& m) {
  Points p;
  p.x = m.x, p.y = m.y, p.z = m.z;
  return p;
}

}  // namespace

void write_msh(const std::string& path, const TriMesh& mesh, const MeshWriteOptions& opt) {
  write_msh_cells(path, {&mesh.points, &mesh.tri, &mesh.face_label, 3, 2, 2, "face_label_"}, opt.msh_version);
}

void write_msh(const std::string& path, const TetMesh& mesh, const MeshWriteOptions& opt) {
  write_msh_cells(path, {&mesh.points, &mesh.tet, &mesh.region, 4, 3, 4, "region_"}, opt.msh_version);
}

TriMesh read_msh_tri(const std::string& path) {
  MshFile m = parse_msh(path);
  if (m.tris.tag.empty()) fail(path, "no triangles in the file (element types 2 or 9)");
  TriMesh t;
  t.points = points_of(m);
  resolve(path, m, m.tris, 3, "triangle element", 2, "face_label_", t.tri, t.face_label);
  return t;
}

TetMesh read_msh_tet(const std::string& path) {
  MshFile m = parse_msh(path);
  if (m.tets.tag.empty() && !m.tris.tag.empty()) return {};  // a surface: read_tri_mesh reads it
  if (m.tets.tag.empty()) fail(path, "no tetrahedra in the file (element types 4 or 11)");
  TetMesh t;
  t.points = points_of(m);
  resolve(path, m, m.tets, 4, "tet element", 3, "region_", t.tet, t.region);
  return t;
}

}  // namespace vseg::meshio
