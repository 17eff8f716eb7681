#!/usr/bin/python3
"""MeshLab vs vseg: smoothing + quadric decimation of marching-cubes surfaces (issue 5, thesis §6.1).

Usage:  /usr/bin/python3 tools/bench/compare_meshlab.py [--vseg build/vseg] [--work DIR]
                                                         [--samples N] [--jobs 2] [--no-meshlab]
                                                         [--solids box,cone,...] [--budgets 2000,...]

Pipeline, identical input for both arms:
  vseg phantom NAME --size 128 --supersample 4        six solids, 4x4x4 partial volume, no noise
  vseg surface mc VOL --iso 0.5 -o NAME_mc.off        vseg's marching cubes (MeshLab has no
                                                      volume MC); OFF keeps the vertex sharing
Then per smoothing arm (none | Taubin | HC) and face budget (2k 5k 10k 20k 35k 50k 100k):
  meshlab-tuned    meshlabserver: smoothing filter, then "Simplification: Quadric Edge Collapse
                   Decimation" with PreserveNormal, PreserveTopology, PlanarQuadric = true (the
                   thesis's settings); every other parameter at MeshLab 2020.09's default.
  meshlab-default  the same with MeshLab's default decimation settings (all three false), at the
                   --default-budgets only (2k, 10k, 50k: it only has to show the spikes).
  vseg             vseg surface mc VOL --iso 0.5 --smooth ... --faces N (taubin_smooth /
                   hc_smooth + decimate_qem with DecimateParams defaults).
Distances: vseg eval sdf MESH... --solid NAME --grid VOL --both (mesh -> exact surface of the
solid, and exact surface -> mesh), voxel units. Tables: mean and RMS of mesh -> solid averaged
over the six solids; symmetric Hausdorff (larger directed max) averaged over the solids.
Verdict per cell: vseg's mean AND RMS <= 1.10 x meshlab-tuned's. The issue wants >= 80 %.

Parameter choices (MeshLab 2020.09 XML names, checked against `meshlabserver -d` and by the
output changing when each is toggled):
  Taubin Smooth:         lambda 0.5, mu -0.53, stepSmoothNum 10, Selected false
                         vseg: TaubinParams{lambda 0.5, mu -0.53, steps 10}
  HC Laplacian Smooth:   no parameters, one step (MeshLab's HC: alpha 0, beta 0.5 in the
                         Vollmer et al. notation) -> vseg: HcParams{alpha 0, beta 0.5, 1 iteration}
  Quadric Edge Collapse: TargetFaceNum N, TargetPerc 0, QualityThr 0.3, PreserveBoundary false,
                         BoundaryWeight 1, PreserveNormal, PreserveTopology, OptimalPlacement true,
                         PlanarQuadric, PlanarWeight 0.001, QualityWeight false, AutoClean true,
                         Selected false
                         vseg: DecimateParams defaults (src/surface/decimate.hpp documents them).
Layout: one meshlabserver run per (solid, smoothing, setting) loads the MC mesh as 7 layers and
decimates layer i to budget i (MeshLab's start-up dominates otherwise); xvfb-run -a because
MeshLab needs an X display (QT offscreen does not work). At most --jobs (2) runs at a time,
each with OMP_NUM_THREADS=1. Everything lands in --work (default /tmp/vseg_meshlab); the
volumes, MC meshes and MeshLab outputs are reused when present (delete the directory to
recompute them), the vseg arm and the distances are recomputed on every run.
Run time here (2 loaded cores): ~14 min from scratch, ~4 min with the MeshLab outputs cached.

Result of the first full run (2026-12-12): vseg within 10% of MeshLab-tuned (mean
and RMS) in 126/126 cells (108/108 with real decimation). MeshLab's default settings did NOT
grow spikes in the mean here (0.04-0.05 voxel, not the thesis's 0.3-2), but raise the Hausdorff
distance after Taubin (1.05-1.41 vs 0.74-0.78 voxel) and leave the box non-manifold at 2k faces.

Also checked (item 4 of the issue): MC output closed 2-manifold for every solid, for the bunny
voxelised at 128^3 and for Cranium at iso 300 (component count); vseg-decimated meshes closed
2-manifolds with face count within 1 % of the target (solids and bunny).
"""
import argparse
import concurrent.futures as cf
import os
import re
import shutil
import subprocess
import sys

SOLIDS = ["box", "cylinder", "cone", "hemisphere", "pyramid", "sphere"]
BUDGETS = [2000, 5000, 10000, 20000, 35000, 50000, 100000]
SMOOTH = ["none", "taubin", "hc"]
SETTINGS = ["tuned", "default"]
REFERENCE = {  # issue 5: MeshLab, mean distance (voxel), averaged over the solids
    ("none", 10000): 0.052, ("taubin", 10000): 0.044, ("hc", 10000): 0.049,
    ("none", 2000): 0.058, ("taubin", 2000): 0.052, ("hc", 2000): 0.057,
}

SMOOTH_XML = {
    "none": "",
    "taubin": """ <filter name="Taubin Smooth">
  <Param type="RichFloat" value="0.5" name="lambda"/>
  <Param type="RichFloat" value="-0.53" name="mu"/>
  <Param type="RichInt" value="10" name="stepSmoothNum"/>
  <Param type="RichBool" value="false" name="Selected"/>
 </filter>
""",
    "hc": """ <filter name="HC Laplacian Smooth"/>
""",
}


def decimate_xml(faces, tuned):
    b = "true" if tuned else "false"
    return f""" <filter name="Simplification: Quadric Edge Collapse Decimation">
  <Param type="RichInt" value="{faces}" name="TargetFaceNum"/>
  <Param type="RichFloat" value="0" name="TargetPerc"/>
  <Param type="RichFloat" value="0.3" name="QualityThr"/>
  <Param type="RichBool" value="false" name="PreserveBoundary"/>
  <Param type="RichFloat" value="1" name="BoundaryWeight"/>
  <Param type="RichBool" value="{b}" name="PreserveNormal"/>
  <Param type="RichBool" value="{b}" name="PreserveTopology"/>
  <Param type="RichBool" value="true" name="OptimalPlacement"/>
  <Param type="RichBool" value="{b}" name="PlanarQuadric"/>
  <Param type="RichFloat" value="0.001" name="PlanarWeight"/>
  <Param type="RichBool" value="false" name="QualityWeight"/>
  <Param type="RichBool" value="true" name="AutoClean"/>
  <Param type="RichBool" value="false" name="Selected"/>
 </filter>
"""


def run(cmd, env=None, check=True):
    e = dict(os.environ, OMP_NUM_THREADS="1")
    if env:
        e.update(env)
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=e)
    if check and r.returncode != 0:
        sys.exit(f"compare_meshlab: command failed ({r.returncode}): {' '.join(cmd)}\n{r.stdout[-2000:]}")
    return r.stdout


WROTE = re.compile(r"wrote (\S+): (\d+) vertices, (\d+) faces, (closed 2-manifold|not closed/manifold), (\d+) component")


def parse_wrote(out):
    m = WROTE.search(out)
    if not m:
        sys.exit("compare_meshlab: unexpected vseg output:\n" + out)
    return {"faces": int(m.group(3)), "closed": m.group(4) == "closed 2-manifold", "components": int(m.group(5))}


def meshlab_job(mc, outs, smooth, tuned, work):
    """One meshlabserver run: layer i <- smooth + decimate(mc, budget i). outs: [(budget, path)]."""
    if all(os.path.exists(p) for _, p in outs):
        return
    script = ["<!DOCTYPE FilterScript>\n<FilterScript>\n"]
    for i, (faces, _) in enumerate(outs):
        script.append(f""" <filter name="Change the current layer">
  <Param type="RichMesh" value="{i}" name="layer"/>
 </filter>
""")
        script.append(SMOOTH_XML[smooth])
        script.append(decimate_xml(faces, tuned))
    script.append("</FilterScript>\n")
    tag = os.path.basename(outs[0][1]).rsplit("_", 1)[0]
    mlx = os.path.join(work, tag + ".mlx")
    with open(mlx, "w") as f:
        f.write("".join(script))
    cmd = ["xvfb-run", "-a", "meshlabserver"]
    for _ in outs:
        cmd += ["-i", mc]
    tmp = []
    for i, (_, p) in enumerate(outs):
        t = p + ".tmp.off"
        tmp.append(t)
        cmd += ["-o", t, "-l", str(i)]
    cmd += ["-s", mlx]
    out = run(cmd, check=False)
    for t, (_, p) in zip(tmp, outs):
        if not os.path.exists(t):
            sys.exit(f"compare_meshlab: meshlabserver wrote no {t}:\n{out[-3000:]}")
        os.replace(t, p)


def vseg_job(vseg, vol, smooth, faces, out):
    cmd = [vseg, "surface", "mc", vol, "--iso", "0.5", "-o", out]
    if smooth != "none":
        cmd += ["--smooth", smooth, "--iterations", "10" if smooth == "taubin" else "1"]
    if faces:
        cmd += ["--faces", str(faces)]
    return parse_wrote(run(cmd))


EVAL_ROW = re.compile(r"^(mesh->solid|solid->mesh)\s+(\d+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)", re.M)


def eval_job(vseg, solid, vol, meshes, samples):
    out = run([vseg, "eval", "sdf", *meshes, "--solid", solid, "--grid", vol, "--samples", str(samples), "--both"])
    blocks = out.split("mesh  = ")[1:]
    res = {}
    for path, blk in zip(meshes, blocks):
        rows = {m.group(1): m for m in EVAL_ROW.finditer(blk)}
        f, b = rows["mesh->solid"], rows["solid->mesh"]
        faces = int(re.match(r"\S+ \((\d+) faces\)", blk).group(1))
        res[path] = {"mean": float(f.group(6)), "rms": float(f.group(7)), "max_f": float(f.group(8)),
                     "max_b": float(b.group(8)), "mean_b": float(b.group(6)),
                     "hd": max(float(f.group(8)), float(b.group(8))), "faces": faces}
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--vseg", default=os.path.join(here, "..", "..", "build", "vseg"))
    ap.add_argument("--work", default="/tmp/vseg_meshlab")
    ap.add_argument("--samples", type=int, default=200000)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--no-meshlab", action="store_true")
    ap.add_argument("--solids", default=",".join(SOLIDS))
    ap.add_argument("--budgets", default=",".join(map(str, BUDGETS)))
    ap.add_argument("--default-budgets", default="2000,10000,50000",
                    help="budgets for the meshlab-default arm (it only shows the spikes; kept short for time)")
    ap.add_argument("--data", default=os.path.join(here, "..", "..", "data"))
    ap.add_argument("--skip-extra", action="store_true", help="skip the bunny and Cranium topology checks")
    a = ap.parse_args()
    vseg = os.path.abspath(a.vseg)
    solids = a.solids.split(",")
    budgets = [int(x) for x in a.budgets.split(",")]
    default_budgets = [int(x) for x in a.default_budgets.split(",")]
    jobs = max(1, min(a.jobs, 2))
    work = a.work
    os.makedirs(work, exist_ok=True)
    have_meshlab = not a.no_meshlab and shutil.which("meshlabserver") and shutil.which("xvfb-run")
    arms = (["tuned", "default"] if have_meshlab else []) + ["vseg"]

    # 1. volumes and MC meshes (cached)
    vols, mc_info = {}, {}
    for s in solids:
        vol = os.path.join(work, f"{s}.nii.gz")
        if not os.path.exists(vol):
            run([vseg, "phantom", s, "-o", vol, "--size", "128", "--supersample", "4"])
        vols[s] = vol
        mc = os.path.join(work, f"{s}_mc.off")
        mc_info[s] = vseg_job(vseg, vol, "none", 0, mc)

    # 2. smoothing + decimation, both arms
    paths = {}  # (arm, solid, smooth, faces) -> mesh path ; faces 0 = undecimated
    vinfo = {}
    tasks = []
    with cf.ThreadPoolExecutor(max_workers=jobs) as ex:
        for s in solids:
            mc = os.path.join(work, f"{s}_mc.off")
            for sm in SMOOTH:
                for setting in (["tuned", "default"] if have_meshlab else []):
                    bl = budgets if setting == "tuned" else [n for n in budgets if n in default_budgets]
                    outs = [(n, os.path.join(work, f"ml_{setting}_{s}_{sm}_{n}.off")) for n in bl]
                    for n, p in outs:
                        paths[(setting, s, sm, n)] = p
                    tasks.append(ex.submit(meshlab_job, mc, outs, sm, setting == "tuned", work))
                for n in [0] + budgets:
                    p = os.path.join(work, f"vseg_{s}_{sm}_{n}.off")
                    paths[("vseg", s, sm, n)] = p

                    def vj(s=s, sm=sm, n=n, p=p):
                        vinfo[(s, sm, n)] = vseg_job(vseg, vols[s], sm, n, p)
                    tasks.append(ex.submit(vj))
        for t in tasks:
            t.result()

    # 3. distances (one eval process per solid: the true-surface samples are shared)
    dist = {}
    with cf.ThreadPoolExecutor(max_workers=jobs) as ex:
        fut = {}
        for s in solids:
            ms = [p for k, p in paths.items() if k[1] == s]
            fut[s] = ex.submit(eval_job, vseg, s, vols[s], ms, a.samples)
        for s in solids:
            dist.update(fut[s].result())

    def avg(arm, sm, n, key):
        return sum(dist[paths[(arm, s, sm, n)]][key] for s in solids) / len(solids)

    # 4. tables
    print(f"\nMean / RMS distance mesh -> true surface (voxel units), averaged over {len(solids)} solids "
          f"({', '.join(solids)}), 128^3, MC iso 0.5; {a.samples} samples per mesh")
    print("vseg MC faces: " + ", ".join(f"{s} {mc_info[s]['faces']}" for s in solids))
    hdr = f"{'smooth':7s} {'faces':>6s} |"
    for arm in arms:
        hdr += f" {arm + ' mean':>13s} {'rms':>7s} {'HD':>6s} |"
    hdr += " verdict"
    print(hdr)
    print("-" * len(hdr))
    good = total = good_nt = total_nt = 0
    worse = []
    csv = []
    for sm in SMOOTH:
        for n in [0] + budgets:
            line = f"{sm:7s} {('MC' if n == 0 else str(n)):>6s} |"
            for arm in arms:
                if (n == 0 and arm != "vseg") or (arm, solids[0], sm, n) not in paths:
                    line += f" {'':>13s} {'':>7s} {'':>6s} |"
                    continue
                line += f" {avg(arm, sm, n, 'mean'):13.4f} {avg(arm, sm, n, 'rms'):7.4f} {avg(arm, sm, n, 'hd'):6.3f} |"
                csv.append(f"csv,{arm},{sm},{n},{avg(arm, sm, n, 'mean'):.5f},{avg(arm, sm, n, 'rms'):.5f},"
                           f"{avg(arm, sm, n, 'hd'):.4f}")
            if n and "tuned" in arms:
                # per solid: vseg within 10 % of MeshLab (tuned) or better, mean and RMS
                cell_ok = 0
                for s in solids:
                    dv, dm = dist[paths[("vseg", s, sm, n)]], dist[paths[("tuned", s, sm, n)]]
                    ok = dv["mean"] <= 1.10 * dm["mean"] and dv["rms"] <= 1.10 * dm["rms"]
                    cell_ok += ok
                    good += ok
                    total += 1
                    if n < mc_info[s]["faces"]:  # a budget at or above the MC face count decimates nothing
                        good_nt += ok
                        total_nt += 1
                    if not ok:
                        worse.append(f"{s} {sm} {n}: vseg {dv['mean']:.4f}/{dv['rms']:.4f} vs "
                                     f"MeshLab {dm['mean']:.4f}/{dm['rms']:.4f}")
                va, ma = avg("vseg", sm, n, "mean"), avg("tuned", sm, n, "mean")
                vr, mr = avg("vseg", sm, n, "rms"), avg("tuned", sm, n, "rms")
                line += f" {'ok ' if va <= 1.1 * ma and vr <= 1.1 * mr else 'WORSE'} ({cell_ok}/{len(solids)} solids)"
            ref = REFERENCE.get((sm, n))
            if ref:
                line += f"  [thesis MeshLab {ref:.3f}]"
            print(line)
    if total:
        print(f"\ncells (solid x smoothing x budget) where vseg is within 10% of MeshLab-tuned or better "
              f"(mean and RMS): {good}/{total} = {100.0 * good / total:.1f}% (issue: >= 80%)")
        if total_nt:
            print(f"  counting only cells whose budget is below the MC face count (real decimation): "
                  f"{good_nt}/{total_nt} = {100.0 * good_nt / total_nt:.1f}%")
        for w in worse:
            print("  worse: " + w)
        # per solid, the budgets the thesis quotes
        print(f"\nPer solid, mean (voxel) MeshLab-tuned / vseg:")
        print(f"{'smooth':7s} {'faces':>6s} " + " ".join(f"{s:>15s}" for s in solids))
        for sm in SMOOTH:
            for n in (2000, 10000):
                if n not in budgets:
                    continue
                print(f"{sm:7s} {n:6d} " + " ".join(
                    f"{dist[paths[('tuned', s, sm, n)]]['mean']:7.4f}/{dist[paths[('vseg', s, sm, n)]]['mean']:.4f}"
                    for s in solids))
    print("\n".join(["", "csv,arm,smooth,faces,mean_vox,rms_vox,hausdorff_vox"] + csv))

    # 5. topology of the vseg meshes on the solids
    print("\nTopology (vseg): MC and decimated meshes closed 2-manifolds, faces within 1% of target")
    bad = []
    for s in solids:
        print(f"  {s:10s} MC {mc_info[s]['faces']:7d} faces, "
              f"{'closed 2-manifold' if mc_info[s]['closed'] else 'NOT closed/manifold'}, "
              f"{mc_info[s]['components']} component(s)")
        for (s2, sm, n), inf in sorted(vinfo.items()):
            if s2 != s or n == 0:
                continue
            within = n >= mc_info[s]["faces"] or abs(inf["faces"] - n) <= 0.01 * n
            if not inf["closed"] or not within:
                bad.append(f"{s} {sm} {n}: {inf['faces']} faces, closed={inf['closed']}")
    print(f"  decimated solids: {len(bad)} failure(s)" + "".join("\n    " + b for b in bad))

    if a.skip_extra:
        return
    # 6. bunny voxelised at 128^3, Cranium at the bone iso-value
    bunny_off = os.path.join(a.data, "bunny00.off")
    if os.path.exists(bunny_off):
        bvol = os.path.join(work, "bunny.nii.gz")
        if not os.path.exists(bvol):
            run([vseg, "phantom", "mesh:" + bunny_off, "--size", "128", "-o", bvol])
        bi = vseg_job(vseg, bvol, "none", 0, os.path.join(work, "bunny_mc.off"))
        print(f"  bunny 128^3 MC: {bi['faces']} faces, "
              f"{'closed 2-manifold' if bi['closed'] else 'NOT closed/manifold'}, {bi['components']} component(s)")
        bbad = []
        for sm in SMOOTH:
            for n in budgets:
                if n >= bi["faces"]:
                    continue
                inf = vseg_job(vseg, bvol, sm, n, os.path.join(work, f"bunny_{sm}_{n}.off"))
                if not inf["closed"] or abs(inf["faces"] - n) > 0.01 * n:
                    bbad.append(f"bunny {sm} {n}: {inf['faces']} faces, closed={inf['closed']}")
        print(f"  decimated bunny: {len(bbad)} failure(s)" + "".join("\n    " + b for b in bbad))
    cran = os.path.join(a.data, "Cranium.inv3")
    if os.path.exists(cran):
        out = run([vseg, "surface", "mc", cran, "--iso", "300", "-o", os.path.join(work, "cranium_mc.stl")])
        ci = parse_wrote(out)
        print(f"  Cranium iso 300 MC: {ci['faces']} faces, "
              f"{'closed 2-manifold' if ci['closed'] else 'NOT closed/manifold'}, {ci['components']} component(s)")


if __name__ == "__main__":
    main()
