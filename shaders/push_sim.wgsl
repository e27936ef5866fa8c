// Quasi-static, position-based push rollouts: one workgroup per job.
//
// Each substep the arm tip advances by at most `max_step` along the job's
// polyline; discs are then projected out of the arm capsule and the walls,
// and disc–disc overlaps are relaxed (Jacobi) until nothing moves or
// `iterations` passes are done. Floor friction is implicit: a disc only moves
// when something pushes it. src/sim/quasi_static.rs is the exact CPU copy.
//
// Two discs that did not overlap when the rollout began and have not moved
// since do not overlap now, so only pairs with an awake disc are checked:
// one that has moved, or that overlapped another at the start. `order` lists the
// awake discs first, both parts in index order, so that sums run in the CPU
// copy's order (the pairs skipped add nothing) and awake discs, which check
// every pair, share as few SIMD vectors as possible.
//
// llvmpipe stops every loop of an invocation after 65,535 iterations in all,
// with no error. So the kernel tallies, loop for loop, an upper bound of the
// iterations each invocation has run, and a job that would pass `loop_limit`
// stops with FLAG_LOOP_LIMIT at the start of a substep, for the host to go on
// from there on the CPU copy. Keep the tally in step with the loops.

override WG: u32 = 32u;
const MAX_DISCS: u32 = 256u;
const FLAG_NON_FINITE: u32 = 1u;
const FLAG_LEFT_SHELF: u32 = 2u;
const FLAG_ARM_WALL: u32 = 4u;
const FLAG_TOO_MANY: u32 = 8u;
const FLAG_JAMMED: u32 = 16u;
const FLAG_LOOP_LIMIT: u32 = 32u;
const RELAX_TOL: f32 = 1e-5;

struct Params {
    n_jobs: u32,
    iterations: u32,
    max_step: f32,
    dispatch_x: u32,
    arm_friction: f32,
    jam_depth: f32,
    jam_iterations: u32,
    // Loop iterations an invocation may run (llvmpipe's limit), 0 for no limit.
    loop_limit: u32,
}

struct JobDesc {
    disc_offset: u32,
    n_discs: u32,
    wp_offset: u32,
    n_wp: u32,
    radius: f32,
    arm_radius: f32,
    depth: f32,
    width: f32,
    heading_x: f32,
    heading_y: f32,
    arm_len: f32,
    outside_x: f32,
}

struct JobResult {
    flags: u32,
    substeps: u32,
    executed: u32,
    // Under FLAG_LOOP_LIMIT: the segment and substep to go on from, with
    // the discs as they were when that substep began.
    resume_wp: u32,
    resume_step: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> jobs: array<JobDesc>;
@group(0) @binding(2) var<storage, read> discs_in: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> waypoints: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read_write> discs_out: array<vec2<f32>>;
@group(0) @binding(5) var<storage, read_write> results: array<JobResult>;

var<workgroup> pos: array<vec2<f32>, MAX_DISCS>;
var<workgroup> corr: array<vec2<f32>, MAX_DISCS>;
// Positions at the start of the substep, for the friction of every contact.
var<workgroup> start: array<vec2<f32>, MAX_DISCS>;
var<workgroup> changed: atomic<u32>;
var<workgroup> gap_bits: atomic<u32>;
// The deepest overlap left after a contact solve, as f32 bits (like gap_bits).
var<workgroup> depth_bits: atomic<u32>;
var<workgroup> residual_depth: f32;
// Which discs are awake, and how many. Disc i is only ever woken by
// invocation i % WG (every loop that wakes goes over the discs by index), so
// its flag needs no atomic; each invocation adds its count once a phase.
var<workgroup> awake: array<u32, MAX_DISCS>;
var<workgroup> awake_count: atomic<u32>;
// Disc indices, the awake first; `ordered` awake discs when last built.
var<workgroup> order: array<u32, MAX_DISCS>;
var<workgroup> ordered: u32;

// What invocation 0 tells the workgroup after each phase.
struct Sync {
    // −1 when a disc moved this substep, else the smallest disc–arm gap.
    signal: f32,
    changed: u32,
    // Awake discs at the head of `order`.
    awake: u32,
    // Whether `order` was rebuilt (its loop counts towards the tally).
    built: u32,
}
var<workgroup> sync_state: Sync;

// Bits of the largest finite f32: the identity of the gap minimum. Positive
// floats order like their bit patterns, so atomicMin on the bits is a float min.
const FAR_BITS: u32 = 0x7f7fffffu;
// Slack on the contact-free distance, so f32 rounding never skips a contact.
const GAP_SLACK: f32 = 1e-6;

fn closest_on_segment(p: vec2<f32>, a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    let ab = b - a;
    let l2 = dot(ab, ab);
    var t = 0.0;
    if (l2 > 0.0) {
        t = clamp(dot(p - a, ab) / l2, 0.0, 1.0);
    }
    return a + ab * t;
}

// Distance from a disc centre to the arm capsule's contact surface.
fn arm_gap(p: vec2<f32>, tail: vec2<f32>, tip: vec2<f32>, reach: f32) -> f32 {
    return length(p - closest_on_segment(p, tail, tip)) - reach;
}

// Pushes a disc centre out of the arm capsule (radius arm + r).
fn out_of_arm(p: vec2<f32>, tail: vec2<f32>, tip: vec2<f32>, reach: f32, heading: vec2<f32>) -> vec2<f32> {
    let q = closest_on_segment(p, tail, tip);
    let d = p - q;
    let l = length(d);
    if (l >= reach) {
        return p;
    }
    if (l > 1e-7) {
        return q + d * (reach / l);
    }
    return q + vec2<f32>(-heading.y, heading.x) * reach;
}

// Out of the arm along the normal, then Coulomb friction: the disc's motion
// relative to the arm since the substep began (`origin`) loses its tangential
// part, up to friction × depth (position-based friction).
fn pushed_by_arm(p: vec2<f32>, origin: vec2<f32>, tail: vec2<f32>, tip: vec2<f32>, reach: f32, heading: vec2<f32>, motion: vec2<f32>) -> vec2<f32> {
    let out = out_of_arm(p, tail, tip, reach, heading);
    let depth = length(out - p);
    if (depth == 0.0) {
        return p;
    }
    let n = (out - p) / depth;
    let rel = (out - origin) - motion;
    let t = rel - n * dot(rel, n);
    let tl = length(t);
    if (tl <= 1e-9) {
        return out;
    }
    return out - t * (min(params.arm_friction * depth, tl) / tl);
}

// Keeps a disc inside the S, N and back walls; past the open edge there are none.
fn inside_walls(p: vec2<f32>, job: JobDesc) -> vec2<f32> {
    if (p.x < 0.0) {
        return p;
    }
    let r = job.radius;
    return vec2<f32>(min(p.x, job.depth - r), clamp(p.y, r, job.width - r));
}

fn segment_distance(a: vec2<f32>, b: vec2<f32>, c: vec2<f32>, d: vec2<f32>) -> f32 {
    let d1 = cross2(b - a, c - a);
    let d2 = cross2(b - a, d - a);
    let d3 = cross2(d - c, a - c);
    let d4 = cross2(d - c, b - c);
    if (d1 * d2 < 0.0 && d3 * d4 < 0.0) {
        return 0.0;
    }
    let e1 = length(a - closest_on_segment(a, c, d));
    let e2 = length(b - closest_on_segment(b, c, d));
    let e3 = length(c - closest_on_segment(c, a, b));
    let e4 = length(d - closest_on_segment(d, a, b));
    return min(min(e1, e2), min(e3, e4));
}

fn cross2(u: vec2<f32>, v: vec2<f32>) -> f32 {
    return u.x * v.y - u.y * v.x;
}

fn arm_hits_wall(tail: vec2<f32>, tip: vec2<f32>, job: JobDesc) -> bool {
    if (tip.y < 0.0 || tip.y > job.width || tip.x > job.depth) {
        return true;
    }
    let s0 = vec2<f32>(0.0, 0.0);
    let s1 = vec2<f32>(job.depth, 0.0);
    let n0 = vec2<f32>(0.0, job.width);
    let n1 = vec2<f32>(job.depth, job.width);
    let m = min(segment_distance(tail, tip, s0, s1), min(segment_distance(tail, tip, n0, n1), segment_distance(tail, tip, s1, n1)));
    return m < job.arm_radius;
}

// Wakes disc i (from invocation i % WG only); 1 if it was asleep.
fn wake(i: u32) -> u32 {
    if (awake[i] != 0u) {
        return 0u;
    }
    awake[i] = 1u;
    return 1u;
}

fn add_woken(woken: u32) {
    if (woken != 0u) {
        atomicAdd(&awake_count, woken);
    }
}

fn is_awake(i: u32) -> bool {
    return awake[i] != 0u;
}

// Invocation 0 only: rebuilds `order` if a disc woke since it was last
// built; true if it did. Its loop runs n + 1 times.
fn refresh_order(n: u32) -> bool {
    let m = atomicLoad(&awake_count);
    if (m == ordered) {
        return false;
    }
    var a = 0u;
    var s = m;
    for (var i = 0u; i < n; i += 1u) {
        if (is_awake(i)) {
            order[a] = i;
            a += 1u;
        } else {
            order[s] = i;
            s += 1u;
        }
    }
    ordered = m;
    return true;
}

// Whether disc i overlaps another (the contact test of `correction`).
fn overlaps_any(i: u32, n: u32, r: f32) -> bool {
    var hit = false;
    for (var q = 0u; q < n; q += 1u) {
        let d = pos[i] - pos[q];
        // A little wide: waking a disc too many is harmless.
        hit = hit || (q != i && dot(d, d) < 4.0 * r * r * (1.0 + 1e-4));
    }
    return hit;
}

// The other disc of the t-th pair checked for the disc at order[k]: every
// disc for an awake one, the m awake ones for one asleep.
fn partner(k: u32, m: u32, t: u32) -> u32 {
    if (k < m) {
        return t;
    }
    return order[t];
}

// Pairs checked for the disc at order[k].
fn partners(k: u32, m: u32, n: u32) -> u32 {
    return select(m, n, k < m);
}

// The Jacobi correction of disc order[k]: half of every overlap, away from
// the other disc, and half of the pair's tangential slip this substep, up to
// friction × depth.
fn correction(k: u32, m: u32, n: u32, r: f32) -> vec2<f32> {
    let i = order[k];
    let p = pos[i];
    var c = vec2<f32>(0.0, 0.0);
    let np = partners(k, m, n);
    for (var t = 0u; t < np; t += 1u) {
        let q = partner(k, m, t);
        let d = p - pos[q];
        let l2 = dot(d, d);
        if (q != i && l2 < 4.0 * r * r) {
            let l = sqrt(l2);
            if (l > 1e-7) {
                let depth = 2.0 * r - l;
                let nrm = d / l;
                c += nrm * (depth * 0.5);
                let rel = (p - start[i]) - (pos[q] - start[q]);
                let slip = rel - nrm * dot(rel, nrm);
                let sl = length(slip);
                if (sl > 1e-9) {
                    c -= slip * (0.5 * min(params.arm_friction * depth / sl, 1.0));
                }
            } else if (i < q) {
                c += vec2<f32>(0.0, -r);
            } else {
                c += vec2<f32>(0.0, r);
            }
        }
    }
    return c;
}

// Applies disc i's correction, then the arm and the walls. Any motion at
// all wakes it. x: 1 if it moved past the relaxation's tolerance; y: 1 if
// it woke.
fn apply(i: u32, tail: vec2<f32>, tip: vec2<f32>, reach: f32, heading: vec2<f32>, motion: vec2<f32>, job: JobDesc) -> vec2<u32> {
    let old = pos[i];
    let p = inside_walls(pushed_by_arm(old + corr[i], start[i], tail, tip, reach, heading, motion), job);
    pos[i] = p;
    var woke = 0u;
    if (any(p != old)) {
        woke = wake(i);
    }
    return vec2<u32>(u32(length(p - old) > RELAX_TOL), woke);
}

// How deep disc order[k] still is into the arm, a wall or another disc (0 if
// nowhere). Two discs asleep do not overlap, so their pair adds nothing.
fn residual(k: u32, m: u32, n: u32, tail: vec2<f32>, tip: vec2<f32>, reach: f32, job: JobDesc) -> f32 {
    let i = order[k];
    let p = pos[i];
    let r = job.radius;
    var d = max(-arm_gap(p, tail, tip, reach), 0.0);
    if (p.x >= 0.0) {
        d = max(d, max(max(r - p.y, p.y - (job.width - r)), p.x - (job.depth - r)));
    }
    let np = partners(k, m, n);
    for (var t = 0u; t < np; t += 1u) {
        let q = partner(k, m, t);
        if (q != i) {
            d = max(d, 2.0 * r - length(p - pos[q]));
        }
    }
    return d;
}

// Loops an invocation runs over its discs of `order` in a pair phase
// (`correction` or `residual`), m discs awake: the outer loop, then n + 1
// for each awake disc and m + 1 for each asleep. The awake come first, so
// no invocation holds more than ceil(m / WG) of them.
fn pair_loops(per_lane: u32, m: u32, n: u32) -> u32 {
    let am = min((m + WG - 1u) / WG, per_lane);
    return per_lane + 1u + am * (n + 1u) + (per_lane - am) * (m + 1u);
}

fn over_budget(loops: u32) -> bool {
    return params.loop_limit != 0u && loops > params.loop_limit;
}

fn finite(v: vec2<f32>) -> bool {
    // NaN fails every comparison; infinities exceed any shelf.
    return abs(v.x) < 1e30 && abs(v.y) < 1e30;
}

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let j = wid.y * params.dispatch_x + wid.x;
    if (j >= params.n_jobs) {
        return;
    }
    let job = jobs[j];
    if (job.n_discs > MAX_DISCS) {
        if (lid == 0u) {
            results[j] = JobResult(FLAG_TOO_MANY, 0u, 0u, 0u, 0u);
        }
        return;
    }
    let n = job.n_discs;
    let r = job.radius;
    let reach = job.arm_radius + r;
    let heading = vec2<f32>(job.heading_x, job.heading_y);
    for (var i = lid; i < n; i += WG) {
        pos[i] = discs_in[job.disc_offset + i];
    }
    if (lid == 0u) {
        atomicStore(&gap_bits, FAR_BITS);
        atomicStore(&depth_bits, 0u);
        ordered = 0xffffffffu;
    }
    workgroupBarrier();
    var woken = 0u;
    for (var i = lid; i < n; i += WG) {
        if (overlaps_any(i, n, r)) {
            woken += wake(i);
        }
    }
    add_woken(woken);
    workgroupBarrier();
    if (lid == 0u) {
        refresh_order(n);
        sync_state.awake = ordered;
    }
    var m = workgroupUniformLoad(&sync_state).awake;

    var flags = 0u;
    var substeps = 0u;
    var executed = 0u;
    // FLAG_JAMMED or FLAG_LOOP_LIMIT once the rollout must stop.
    var halt = 0u;
    // Where a FLAG_LOOP_LIMIT stop goes on from, and whether it came within
    // a substep (the discs go back to `start`, that substep is not counted).
    var resume_wp = 0u;
    var resume_step = 0u;
    var rollback = false;
    // The tally: each loop counts its iterations plus the one that exits it.
    let per_lane = (n + WG - 1u) / WG;
    // A relaxation pass: its own iteration, the pair loops and the apply loop.
    let pass_base = 2u + per_lane;
    let build_cost = n + 1u;
    let worst_pass = pass_base + pair_loops(per_lane, n, n) + build_cost;
    let worst_residual = pair_loops(per_lane, n, n);
    // The disc stores at the end and the exit of the waypoint loop.
    let reserve = 3u + per_lane;
    // The loads, the start's overlap test and the first build of `order`.
    var loops = 2u * (per_lane + 1u) + per_lane * (n + 1u) + build_cost;
    for (var k = 0u; k + 1u < job.n_wp && halt == 0u; k += 1u) {
        // This iteration and the exit of its substep loop.
        loops += 2u;
        let a = waypoints[job.wp_offset + k];
        let b = waypoints[job.wp_offset + k + 1u];
        let seg = b - a;
        let len = length(seg);
        if (arm_hits_wall(b - heading * job.arm_len, b, job) || (k == 0u && arm_hits_wall(a - heading * job.arm_len, a, job))) {
            flags |= FLAG_ARM_WALL;
        }
        // Outside the shelf the arm touches nothing; backing out along its own
        // link sweeps no new area. Both take one step.
        let outside = a.x <= job.outside_x + 1e-6 && b.x <= job.outside_x + 1e-6;
        let backward = dot(seg, heading) <= -0.999999 * len;
        var steps = u32(ceil(len / params.max_step));
        if (outside || backward || steps == 0u) {
            steps = 1u;
        }
        let step_len = len / f32(steps);
        var s = 1u;
        loop {
            if (s > steps) {
                break;
            }
            if (over_budget(loops + 2u + per_lane + build_cost + worst_pass + worst_residual + reserve)) {
                halt = FLAG_LOOP_LIMIT;
                resume_wp = k;
                resume_step = s;
                break;
            }
            loops += 2u + per_lane;
            let tip = a + seg * (f32(s) / f32(steps));
            let tail = tip - heading * job.arm_len;
            let motion = seg / f32(steps);
            substeps += 1u;
            executed += 1u;
            // Each invocation folds its discs, then adds one atomic of each.
            var moved = false;
            var woken = 0u;
            var gap = bitcast<f32>(FAR_BITS);
            for (var i = lid; i < n; i += WG) {
                start[i] = pos[i];
                let p = inside_walls(pushed_by_arm(pos[i], pos[i], tail, tip, reach, heading, motion), job);
                if (any(p != pos[i])) {
                    moved = true;
                    woken += wake(i);
                }
                gap = min(gap, max(arm_gap(p, tail, tip, reach), 0.0));
                pos[i] = p;
            }
            if (moved) {
                atomicOr(&changed, 1u);
            }
            add_woken(woken);
            atomicMin(&gap_bits, bitcast<u32>(gap));
            workgroupBarrier();
            if (lid == 0u) {
                let gap = bitcast<f32>(atomicExchange(&gap_bits, FAR_BITS));
                sync_state.signal = select(gap, -1.0, atomicExchange(&changed, 0u) != 0u);
                sync_state.built = u32(refresh_order(n));
                sync_state.awake = ordered;
            }
            let st = workgroupUniformLoad(&sync_state);
            loops += st.built * build_cost;
            m = st.awake;
            let sig = st.signal;
            if (sig > 0.0) {
                // Nothing touches the arm. (A disc the arm overlaps but could
                // not move, pinned to a wall, gives 0 and goes on to the
                // contact solve, which finds the jam.) The arm moves at most step_len per
                // substep and resting discs stay put, so the next substeps that
                // fit in the gap are contact-free: count them without running them.
                let free = u32(max(sig - GAP_SLACK, 0.0) / step_len);
                let jump = min(free, steps - s);
                substeps += jump;
                s += 1u + jump;
                continue;
            }
            // Relax for `iterations` passes (fewer once nothing moves), then
            // measure what overlap is left. Past jam_depth keep relaxing while
            // the overlap shrinks (a long pushed chain), up to jam_iterations
            // passes; an overlap that no pass shrinks is a jam.
            var it = 0u;
            var before = 3.4e38;
            loop {
                let pass_cost = pass_base + pair_loops(per_lane, m, n);
                if (over_budget(loops + pass_cost + build_cost + worst_residual + reserve)) {
                    halt = FLAG_LOOP_LIMIT;
                    resume_wp = k;
                    resume_step = s;
                    rollback = true;
                    substeps -= 1u;
                    executed -= 1u;
                    break;
                }
                loops += pass_cost;
                for (var k = lid; k < n; k += WG) {
                    corr[order[k]] = correction(k, m, n, r);
                }
                workgroupBarrier();
                var relaxed = 0u;
                var woken = 0u;
                for (var i = lid; i < n; i += WG) {
                    let a = apply(i, tail, tip, reach, heading, motion, job);
                    relaxed |= a.x;
                    woken += a.y;
                }
                if (relaxed != 0u) {
                    atomicOr(&changed, 1u);
                }
                add_woken(woken);
                workgroupBarrier();
                if (lid == 0u) {
                    sync_state.changed = atomicExchange(&changed, 0u);
                    sync_state.built = u32(refresh_order(n));
                    sync_state.awake = ordered;
                }
                let sp = workgroupUniformLoad(&sync_state);
                loops += sp.built * build_cost;
                m = sp.awake;
                let settled = sp.changed == 0u;
                it += 1u;
                if (it < params.iterations && !settled) {
                    continue;
                }
                loops += pair_loops(per_lane, m, n);
                var deep = 0.0;
                for (var k = lid; k < n; k += WG) {
                    deep = max(deep, residual(k, m, n, tail, tip, reach, job));
                }
                atomicMax(&depth_bits, bitcast<u32>(deep));
                workgroupBarrier();
                if (lid == 0u) {
                    residual_depth = bitcast<f32>(atomicExchange(&depth_bits, 0u));
                }
                let deepest = workgroupUniformLoad(&residual_depth);
                if (deepest <= params.jam_depth) {
                    break;
                }
                if (settled || it >= params.jam_iterations || deepest > before - RELAX_TOL) {
                    halt = FLAG_JAMMED;
                    break;
                }
                before = deepest;
            }
            if (halt != 0u) {
                break;
            }
            s += 1u;
        }
    }

    for (var i = lid; i < n; i += WG) {
        let p = select(pos[i], start[i], rollback);
        discs_out[job.disc_offset + i] = p;
        if (!finite(p)) {
            atomicOr(&changed, FLAG_NON_FINITE);
        } else if (p.x < 0.0 || p.x > job.depth || p.y < 0.0 || p.y > job.width) {
            atomicOr(&changed, FLAG_LEFT_SHELF);
        }
    }
    workgroupBarrier();
    if (lid == 0u) {
        results[j] = JobResult(flags | halt | atomicLoad(&changed), substeps, executed, resume_wp, resume_step);
        atomicStore(&changed, 0u);
    }
}
