// Quasi-static, position-based push rollouts: one workgroup per job.
//
// Each substep the arm tip advances by at most `max_step` along the job's
// polyline; discs are then projected out of the arm capsule and the walls,
// and disc–disc overlaps are relaxed (Jacobi) until nothing moves or
// `iterations` passes are done. Floor friction is implicit: a disc only moves
// when something pushes it, and a contact's friction moves its centre by the
// share of the slip its spin leaves (`centre_slip`), the rest turning it.
// src/sim/quasi_static.rs is the exact CPU copy.
//
// A disc's pairs are checked against a neighbour list (a Verlet list): the
// discs within 2r + SKIN of it when the list was built, in index order.
// Lists are rebuilt before a pair phase once any disc has moved more than
// SKIN / 2 since; until then no disc left out can be within 2r of it, so
// every pair skipped adds nothing, and the sums run in the CPU copy's order.
// llvmpipe loads workgroup memory one lane at a time, so the pair loops,
// which were most of its time, load a few neighbours instead of every disc.
// A disc with more than LIST_MAX neighbours checks every disc.
//
// A dispatch runs each job for at most `substep_limit` computed substeps, so
// that no dispatch runs long enough to meet a driver's watchdog; a job that
// has more to do pauses (FLAG_PAUSED) with its state in its result and
// discs_out, and the host's next dispatch, with `resume` set, goes on from
// there, bit for bit as if it had not stopped. Jobs that did not pause
// return at once from such a dispatch.
//
// llvmpipe stops every loop of an invocation after 65,535 iterations in all,
// with no error. So the kernel tallies, loop for loop, an upper bound of the
// iterations each invocation has run, and a job that would pass `loop_limit`
// pauses the same way, at the start of a substep (or rolled back to it).
// Keep the tally in step with the loops.
//
// A pick's job names the disc its tool closes on and the waypoint where it
// closes. From there, if the disc is within the tool's reach, it is held: a
// second contact shape of the arm at a fixed offset from the tip, which the
// other discs are pushed out of like the link, and which no pair relaxation
// moves. (src/sim/hold.rs has the model.)

override WG: u32 = 32u;
const MAX_DISCS: u32 = 256u;
const FLAG_NON_FINITE: u32 = 1u;
const FLAG_LEFT_SHELF: u32 = 2u;
const FLAG_ARM_WALL: u32 = 4u;
const FLAG_TOO_MANY: u32 = 8u;
const FLAG_JAMMED: u32 = 16u;
const FLAG_PAUSED: u32 = 32u;
const RELAX_TOL: f32 = 1e-5;
// How far past contact a neighbour list reaches (m). The pushed discs move
// max_step (2 mm) a substep, so their lists last about five substeps; 1, 2,
// 3 and 4 cm ran within about 5% of each other on dense-tier PHIM
// (BENCHMARKS.md, "Neighbour lists").
const SKIN: f32 = 0.02;
// A list goes stale once a disc has moved this far from where it was built:
// half the skin, less a margin far above f32 rounding on a shelf.
const STALE: f32 = 0.5 * SKIN - 1e-5;
// Neighbours a list holds, four 8-bit disc indices a word.
const LIST_MAX: u32 = 12u;
const LIST_WORDS: u32 = 3u;
const LIST_FULL: u32 = 0xffffffffu;
// `held` of a job that holds nothing.
const NO_DISC: u32 = 0xffffffffu;
// The tool takes a disc pressed this far into its face (m): PRESSED in
// src/sim/hold.rs.
const PRESSED: f32 = 0.005;

struct Params {
    n_jobs: u32,
    iterations: u32,
    max_step: f32,
    dispatch_x: u32,
    // 1: this dispatch goes on with the jobs the last one paused.
    resume: u32,
    jam_depth: f32,
    jam_iterations: u32,
    // Loop iterations an invocation may run (llvmpipe's limit), 0 for no limit.
    loop_limit: u32,
    // Substeps a job may compute in this dispatch, 0 for no limit.
    substep_limit: u32,
    // The share of a contact's slip that friction takes out of a disc's
    // centre, the rest turning it (PhysicsParams::centre_slip).
    centre_slip: f32,
    // How far a contact's friction drags a disc sideways per unit of push,
    // over the friction coefficient (PhysicsParams::grip): the arm's and the
    // discs' contacts, not the walls'.
    grip: f32,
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
    // Cylinder–cylinder and arm–cylinder friction of this job's world.
    friction: f32,
    // A pick's disc (NO_DISC for a push), the waypoint where the tool
    // closes, and the tool's reach: across the arm's axis, and from its face.
    held: u32,
    grasp_wp: u32,
    lateral: f32,
    grasp_gap: f32,
}

struct JobResult {
    flags: u32,
    substeps: u32,
    executed: u32,
    // Under FLAG_PAUSED: the segment and substep to go on from, with the
    // discs (in discs_out) as they were when that substep began.
    resume_wp: u32,
    resume_step: u32,
    // 1 when the tool holds its disc, at this offset from the tip.
    holding: u32,
    held_x: f32,
    held_y: f32,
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
// Disc i's neighbour list, where it was built, and its length (LIST_FULL
// past LIST_MAX). Only invocation i % WG reads or writes them: every loop
// over the discs goes by index.
var<workgroup> list: array<u32, MAX_DISCS * LIST_WORDS>;
var<workgroup> list_len: array<u32, MAX_DISCS>;
var<workgroup> anchor: array<vec2<f32>, MAX_DISCS>;
// Set when a disc has moved STALE from its anchor; the longest list built.
var<workgroup> stale: atomic<u32>;
var<workgroup> longest: atomic<u32>;

// What invocation 0 tells the workgroup after each phase.
struct Sync {
    // −1 when a disc moved this substep, else the smallest disc–arm gap.
    signal: f32,
    changed: u32,
    // Whether the lists must be rebuilt before the next pair phase.
    stale: u32,
    // The longest list: the pair loops' length, for the tally.
    longest: u32,
}
var<workgroup> sync_state: Sync;
// The hold, as invocation 0 finds it at the grasp: the disc's offset from
// the tip in xy, and 1 in z when the tool took it.
var<workgroup> hold_state: vec4<f32>;
// The job's result from the dispatch before, for a resume.
var<workgroup> carried: JobResult;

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

// Position-based Coulomb friction at a contact of normal n a disc was
// projected `depth` out of: its slip `rel` loses its tangential part, up to
// friction × depth.
fn rub(out: vec2<f32>, n: vec2<f32>, depth: f32, rel: vec2<f32>, friction: f32) -> vec2<f32> {
    let t = rel - n * dot(rel, n);
    let tl = length(t);
    if (tl <= 1e-9) {
        return out;
    }
    return out - t * (min(friction * depth, tl) / tl);
}

// Out of the arm along the normal, then friction: the disc's centre follows
// the arm's tangential motion since the substep began (`origin`) by the
// share its spin leaves (centre_slip), up to grip × depth.
fn pushed_by_arm(p: vec2<f32>, origin: vec2<f32>, tail: vec2<f32>, tip: vec2<f32>, reach: f32, heading: vec2<f32>, motion: vec2<f32>, friction: f32) -> vec2<f32> {
    let out = out_of_arm(p, tail, tip, reach, heading);
    let depth = length(out - p);
    if (depth == 0.0) {
        return p;
    }
    return rub(out, (out - p) / depth, depth, (out - origin) - motion * params.centre_slip, friction);
}

// Out of the arm's link, then out of the disc it holds (if any), which is a
// second contact shape of the arm, 2r from its centre.
fn pushed_by_tool(p: vec2<f32>, origin: vec2<f32>, tail: vec2<f32>, tip: vec2<f32>, reach: f32, heading: vec2<f32>, motion: vec2<f32>, job: JobDesc, hold: vec4<f32>, grip: f32) -> vec2<f32> {
    let q = pushed_by_arm(p, origin, tail, tip, reach, heading, motion, grip);
    if (hold.z == 0.0) {
        return q;
    }
    let c = tip + hold.xy;
    return pushed_by_arm(q, origin, c, c, 2.0 * job.radius, heading, motion, grip);
}

// The distance from a disc centre to the nearer of the arm's surfaces.
fn tool_gap(p: vec2<f32>, tail: vec2<f32>, tip: vec2<f32>, reach: f32, job: JobDesc, hold: vec4<f32>) -> f32 {
    let g = arm_gap(p, tail, tip, reach);
    if (hold.z == 0.0) {
        return g;
    }
    let c = tip + hold.xy;
    return min(g, arm_gap(p, c, c, 2.0 * job.radius));
}

// Whether the tool takes a disc `d` from the tip (Grasp::captures, in f32).
fn captures(d: vec2<f32>, heading: vec2<f32>, reach: f32, job: JobDesc) -> bool {
    let along = dot(d, heading) - reach;
    let across = abs(d.x * heading.y - d.y * heading.x);
    return across <= job.lateral && along >= -PRESSED && along <= job.grasp_gap;
}

fn clamp_to_walls(p: vec2<f32>, job: JobDesc) -> vec2<f32> {
    let r = job.radius;
    return vec2<f32>(min(p.x, job.depth - r), clamp(p.y, r, job.width - r));
}

// Keeps a disc inside the S, N and back walls (past the open edge there are
// none), with the walls' friction against its slide along them since
// `origin`.
fn inside_walls(p: vec2<f32>, origin: vec2<f32>, job: JobDesc) -> vec2<f32> {
    if (p.x < 0.0) {
        return p;
    }
    let q = clamp_to_walls(p, job);
    let depth = length(q - p);
    if (depth == 0.0) {
        return q;
    }
    return clamp_to_walls(rub(q, (q - p) / depth, depth, q - origin, job.friction), job);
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

// Builds disc i's list from the discs within 2r + SKIN, in index order;
// returns the length its pair loops run (n when it is full). Its loop runs
// n + 1 times.
fn build_list(i: u32, n: u32, r: f32) -> u32 {
    let p = pos[i];
    let within = (2.0 * r + SKIN) * (2.0 * r + SKIN);
    var len = 0u;
    var word = 0u;
    for (var q = 0u; q < n; q += 1u) {
        let d = p - pos[q];
        if (q != i && dot(d, d) < within) {
            if (len < LIST_MAX) {
                word |= q << (8u * (len % 4u));
                if (len % 4u == 3u) {
                    list[i * LIST_WORDS + len / 4u] = word;
                    word = 0u;
                }
            }
            len += 1u;
        }
    }
    if (len < LIST_MAX && len % 4u != 0u) {
        list[i * LIST_WORDS + len / 4u] = word;
    }
    anchor[i] = p;
    if (len > LIST_MAX) {
        list_len[i] = LIST_FULL;
        return n;
    }
    list_len[i] = len;
    return len;
}

// The t-th partner of disc i; `word` holds the list word of t, loaded when
// t reaches it.
fn partner(i: u32, t: u32, full: bool, word: ptr<function, u32>) -> u32 {
    if (full) {
        return t;
    }
    if (t % 4u == 0u) {
        *word = list[i * LIST_WORDS + t / 4u];
    }
    return (*word >> (8u * (t % 4u))) & 0xffu;
}

// The Jacobi correction of disc i: half of every overlap, away from the
// other disc, and half of the pair's tangential slip this substep, up to
// grip × depth (the job's friction times params.grip).
fn correction(i: u32, n: u32, r: f32, grip: f32, held: u32) -> vec2<f32> {
    let p = pos[i];
    // llvmpipe loads workgroup memory one lane at a time, so each value is
    // loaded once.
    let moved = p - start[i];
    var c = vec2<f32>(0.0, 0.0);
    // Its list's partners, or every disc once the list is full.
    let listed = list_len[i];
    let full = listed == LIST_FULL;
    let np = select(listed, n, full);
    var word = 0u;
    for (var t = 0u; t < np; t += 1u) {
        let q = partner(i, t, full, &word);
        let pq = pos[q];
        let d = p - pq;
        let l2 = dot(d, d);
        if (q != i && q != held && l2 < 4.0 * r * r) {
            let l = sqrt(l2);
            if (l > 1e-7) {
                let depth = 2.0 * r - l;
                let nrm = d / l;
                c += nrm * (depth * 0.5);
                let rel = moved - (pq - start[q]);
                let slip = rel - nrm * dot(rel, nrm);
                let sl = length(slip);
                if (sl > 1e-9) {
                    c -= slip * (0.5 * min(grip * depth / sl, params.centre_slip));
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

// Whether a disc at p has moved far enough from its list's anchor that the
// lists must be rebuilt.
fn left_anchor(i: u32, p: vec2<f32>) -> bool {
    return length(p - anchor[i]) > STALE;
}

// Applies disc i's correction, then the arm and the walls. x: 1 if it
// moved past the relaxation's tolerance; y: 1 if it left its anchor.
fn apply(i: u32, tail: vec2<f32>, tip: vec2<f32>, reach: f32, heading: vec2<f32>, motion: vec2<f32>, job: JobDesc, hold: vec4<f32>, grip: f32) -> vec2<u32> {
    let old = pos[i];
    let p = inside_walls(pushed_by_tool(old + corr[i], start[i], tail, tip, reach, heading, motion, job, hold, grip), start[i], job);
    pos[i] = p;
    return vec2<u32>(u32(length(p - old) > RELAX_TOL), u32(left_anchor(i, p)));
}

// How deep disc i still is into the arm, a wall or another disc (0 if
// nowhere). A disc off its list is more than 2r away and adds nothing.
fn residual(i: u32, n: u32, tail: vec2<f32>, tip: vec2<f32>, reach: f32, job: JobDesc) -> f32 {
    let p = pos[i];
    let r = job.radius;
    var d = max(-arm_gap(p, tail, tip, reach), 0.0);
    if (p.x >= 0.0) {
        d = max(d, max(max(r - p.y, p.y - (job.width - r)), p.x - (job.depth - r)));
    }
    // Its list's partners, or every disc once the list is full.
    let listed = list_len[i];
    let full = listed == LIST_FULL;
    let np = select(listed, n, full);
    var word = 0u;
    for (var t = 0u; t < np; t += 1u) {
        let q = partner(i, t, full, &word);
        if (q != i) {
            d = max(d, 2.0 * r - length(p - pos[q]));
        }
    }
    return d;
}

// Loops an invocation runs in a pair phase whose lists run `len` long: the
// outer loop over its discs, then len + 1 for each.
fn pair_loops(per_lane: u32, len: u32) -> u32 {
    return per_lane + 1u + per_lane * (len + 1u);
}

fn over_budget(loops: u32) -> bool {
    return params.loop_limit != 0u && loops > params.loop_limit;
}

fn finite(v: vec2<f32>) -> bool {
    // NaN fails every comparison; infinities exceed any shelf.
    return abs(v.x) < 1e30 && abs(v.y) < 1e30;
}

// Rebuilds every disc's list (each invocation its own discs') and returns
// the longest pair loop of the workgroup. Call it from uniform control flow.
fn rebuild_lists(lid: u32, n: u32, r: f32) -> u32 {
    var most = 0u;
    for (var i = lid; i < n; i += WG) {
        most = max(most, build_list(i, n, r));
    }
    atomicMax(&longest, most);
    workgroupBarrier();
    if (lid == 0u) {
        sync_state.longest = atomicExchange(&longest, 0u);
    }
    return workgroupUniformLoad(&sync_state).longest;
}

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32) {
    let j = wid.y * params.dispatch_x + wid.x;
    if (j >= params.n_jobs) {
        return;
    }
    // A resume goes on from the state the last dispatch left: the discs in
    // discs_out, the rest in the result. A job it did not pause is done.
    var past = JobResult(0u, 0u, 0u, 0u, 1u, 0u, 0.0, 0.0);
    if (params.resume != 0u) {
        if (lid == 0u) {
            carried = results[j];
        }
        past = workgroupUniformLoad(&carried);
        if ((past.flags & FLAG_PAUSED) == 0u) {
            return;
        }
    }
    let job = jobs[j];
    if (job.n_discs > MAX_DISCS) {
        if (lid == 0u) {
            results[j] = JobResult(FLAG_TOO_MANY, 0u, 0u, 0u, 0u, 0u, 0.0, 0.0);
        }
        return;
    }
    let n = job.n_discs;
    let r = job.radius;
    let reach = job.arm_radius + r;
    let heading = vec2<f32>(job.heading_x, job.heading_y);
    for (var i = lid; i < n; i += WG) {
        if (params.resume != 0u) {
            pos[i] = discs_out[job.disc_offset + i];
        } else {
            pos[i] = discs_in[job.disc_offset + i];
        }
    }
    if (lid == 0u) {
        atomicStore(&gap_bits, FAR_BITS);
        atomicStore(&depth_bits, 0u);
    }
    workgroupBarrier();
    // The pair loops' length while the lists last.
    var len = rebuild_lists(lid, n, r);
    // The hold (hold_state), uniform once the grasp is past; and the disc
    // held, NO_DISC until then.
    var hold = vec4<f32>(past.held_x, past.held_y, f32(past.holding), 0.0);
    var held = select(NO_DISC, job.held, past.holding != 0u);

    var flags = past.flags & FLAG_ARM_WALL;
    var substeps = past.substeps;
    var executed = past.executed;
    // Where this dispatch's substep limit is reached.
    let executed_limit = select(0xffffffffu, executed + min(params.substep_limit, 0xffffffffu - executed), params.substep_limit != 0u);
    // The substep the first segment starts from.
    var first_step = past.resume_step;
    // FLAG_JAMMED or FLAG_PAUSED once the rollout must stop.
    var halt = 0u;
    // Where a FLAG_PAUSED stop goes on from, and whether it came within
    // a substep (the discs go back to `start`, that substep is not counted).
    var resume_wp = 0u;
    var resume_step = 0u;
    var rollback = false;
    // Whether the lists must be rebuilt before the next pair phase.
    var rebuild = false;
    // The tally: each loop counts its iterations plus the one that exits it.
    let per_lane = (n + WG - 1u) / WG;
    // A relaxation pass: its own iteration and the apply loop (its pair
    // loops are counted apart).
    let pass_base = 2u + per_lane;
    // Rebuilding the lists: the loop over the discs and n + 1 for each.
    let build_cost = pair_loops(per_lane, n);
    // The most a pair phase can run, lists rebuilt first, and a pass.
    let worst_pairs = build_cost + pair_loops(per_lane, n);
    let worst_pass = pass_base + worst_pairs;
    // The disc stores at the end and the exit of the waypoint loop.
    let reserve = 3u + per_lane;
    // The loads and the first lists.
    var loops = per_lane + 1u + build_cost;
    for (var k = past.resume_wp; k + 1u < job.n_wp && halt == 0u; k += 1u) {
        // This iteration and the exit of its substep loop.
        loops += 2u;
        let a = waypoints[job.wp_offset + k];
        let b = waypoints[job.wp_offset + k + 1u];
        let seg = b - a;
        let seg_len = length(seg);
        if (arm_hits_wall(b - heading * job.arm_len, b, job) || (k == 0u && arm_hits_wall(a - heading * job.arm_len, a, job))) {
            flags |= FLAG_ARM_WALL;
        }
        // A segment gone on with mid-way has its grasp behind it.
        let s0 = first_step;
        first_step = 1u;
        if (k == job.grasp_wp && job.held != NO_DISC && s0 == 1u) {
            if (lid == 0u) {
                let d = pos[job.held] - a;
                hold_state = vec4<f32>(d, select(0.0, 1.0, captures(d, heading, reach, job)), 0.0);
            }
            hold = workgroupUniformLoad(&hold_state);
            held = select(NO_DISC, job.held, hold.z != 0.0);
        }
        // Outside the shelf the arm touches nothing; backing out along its own
        // link sweeps no new area. Both take one step. A held disc leads the
        // arm: it may be in the shelf, and sweeps new area backing out.
        let outside = a.x <= job.outside_x + 1e-6 && b.x <= job.outside_x + 1e-6 && held == NO_DISC;
        let backward = dot(seg, heading) <= -0.999999 * seg_len && held == NO_DISC;
        var steps = u32(ceil(seg_len / params.max_step));
        if (outside || backward || steps == 0u) {
            steps = 1u;
        }
        let step_len = seg_len / f32(steps);
        var s = s0;
        loop {
            if (s > steps) {
                break;
            }
            if (over_budget(loops + 2u + per_lane + worst_pass + worst_pairs + reserve) || executed >= executed_limit) {
                halt = FLAG_PAUSED;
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
            var away = false;
            var gap = bitcast<f32>(FAR_BITS);
            for (var i = lid; i < n; i += WG) {
                start[i] = pos[i];
                if (i == held) {
                    let c = tip + hold.xy;
                    away = away || left_anchor(i, c);
                    pos[i] = c;
                    continue;
                }
                let p = inside_walls(pushed_by_tool(pos[i], pos[i], tail, tip, reach, heading, motion, job, hold, job.friction * params.grip), pos[i], job);
                if (any(p != pos[i])) {
                    moved = true;
                    away = away || left_anchor(i, p);
                }
                gap = min(gap, max(tool_gap(p, tail, tip, reach, job, hold), 0.0));
                pos[i] = p;
            }
            if (moved) {
                atomicOr(&changed, 1u);
            }
            if (away) {
                atomicOr(&stale, 1u);
            }
            atomicMin(&gap_bits, bitcast<u32>(gap));
            workgroupBarrier();
            if (lid == 0u) {
                let gap = bitcast<f32>(atomicExchange(&gap_bits, FAR_BITS));
                sync_state.signal = select(gap, -1.0, atomicExchange(&changed, 0u) != 0u);
                sync_state.stale = atomicExchange(&stale, 0u);
            }
            let st = workgroupUniformLoad(&sync_state);
            rebuild = rebuild || st.stale != 0u;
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
            // passes; an overlap that no pass shrinks is a jam. The grip is how
            // far friction drags a disc sliding on a tipped load; whether a
            // wedge holds against the arm is Coulomb's cone, so a round that
            // stalls with the grip relaxes on with the friction alone, and
            // only a stall there is a jam.
            var it = 0u;
            var before = 3.4e38;
            var by_mu = false;
            loop {
                let grip = job.friction * select(params.grip, 1.0, by_mu);
                let pairs_now = select(pair_loops(per_lane, len), worst_pairs, rebuild);
                if (over_budget(loops + pass_base + pairs_now + worst_pairs + reserve)) {
                    halt = FLAG_PAUSED;
                    resume_wp = k;
                    resume_step = s;
                    rollback = true;
                    substeps -= 1u;
                    executed -= 1u;
                    break;
                }
                if (rebuild) {
                    loops += build_cost;
                    len = rebuild_lists(lid, n, r);
                    rebuild = false;
                }
                loops += pass_base + pair_loops(per_lane, len);
                for (var i = lid; i < n; i += WG) {
                    corr[i] = correction(i, n, r, grip, held);
                }
                workgroupBarrier();
                var relaxed = 0u;
                var away = 0u;
                for (var i = lid; i < n; i += WG) {
                    if (i == held) {
                        continue;
                    }
                    let a = apply(i, tail, tip, reach, heading, motion, job, hold, grip);
                    relaxed |= a.x;
                    away |= a.y;
                }
                if (relaxed != 0u) {
                    atomicOr(&changed, 1u);
                }
                if (away != 0u) {
                    atomicOr(&stale, 1u);
                }
                workgroupBarrier();
                if (lid == 0u) {
                    sync_state.changed = atomicExchange(&changed, 0u);
                    sync_state.stale = atomicExchange(&stale, 0u);
                }
                let sp = workgroupUniformLoad(&sync_state);
                rebuild = rebuild || sp.stale != 0u;
                let settled = sp.changed == 0u;
                it += 1u;
                if (it < params.iterations && !settled) {
                    continue;
                }
                if (rebuild) {
                    loops += build_cost;
                    len = rebuild_lists(lid, n, r);
                    rebuild = false;
                }
                loops += pair_loops(per_lane, len);
                var deep = 0.0;
                for (var i = lid; i < n; i += WG) {
                    if (i != held) {
                        deep = max(deep, residual(i, n, tail, tip, reach, job));
                    }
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
                    if (!by_mu) {
                        by_mu = true;
                        it = 0u;
                        before = 3.4e38;
                        continue;
                    }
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
        results[j] = JobResult(flags | halt | atomicLoad(&changed), substeps, executed, resume_wp, resume_step, u32(held != NO_DISC), hold.x, hold.y);
        atomicStore(&changed, 0u);
    }
}
