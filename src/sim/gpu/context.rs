use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use glam::DVec2;
use rayon::prelude::*;

use super::adapter::{AdapterChoice, best_adapter, workgroup_size};
use super::buffers::{Buffers, Packed, bind_group_layout, read_back};
use super::layout::{GpuJob, GpuParams, GpuResult, NO_DISC, flags};
use crate::error::{Error, Result};
use crate::sim::quasi_static::MAX_DISCS;
use crate::sim::{BackendInfo, Job, Outcome, PhysicsParams, Simulator};
use crate::walls::{arm_length, outside_x};

/// Most workgroups along one dispatch dimension (WebGPU's guaranteed limit).
const MAX_GROUPS: u32 = 65_535;

struct Device {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    limits: wgpu::Limits,
    buffers: Option<Buffers>,
}

/// The WGSL push simulator on a wgpu device.
pub struct GpuSim {
    params: PhysicsParams,
    info: BackendInfo,
    device_type: wgpu::DeviceType,
    lost: Arc<AtomicBool>,
    /// Whether the note on jobs sent to the CPU copy was printed.
    said_offloaded: AtomicBool,
    /// Times a dispatch went on with a job the one before paused.
    resumes: std::sync::atomic::AtomicUsize,
    /// Jobs one of whose substeps alone passes llvmpipe's loop limit; the
    /// CPU copy went on with them.
    cpu_copy_jobs: std::sync::atomic::AtomicUsize,
    /// Computed substeps on the device and on the CPU copy.
    on_device: AtomicU64,
    on_cpu_copy: AtomicU64,
    /// Seconds and jobs of every batch so far, to cut a batch that would
    /// run past a deadline. Jobs differ a lot, so the average is over all.
    timing: Mutex<(f64, u64)>,
    /// Caps the jobs per dispatch below what the device allows (tests of the split).
    max_jobs: std::sync::atomic::AtomicUsize,
    /// A loop limit below the adapter's own, 0 for none (tests of the stop
    /// and resume).
    loop_cap: std::sync::atomic::AtomicU32,
    device: Mutex<Device>,
}

impl GpuSim {
    /// Opens the best adapter allowed by `choice` and builds the pipeline.
    pub fn new(params: PhysicsParams, choice: AdapterChoice) -> Result<Self> {
        Self::with_workgroup_size(params, choice, None)
    }

    /// As [`GpuSim::new`], with `wg` invocations per workgroup instead of the
    /// adapter kind's own (1 to 256), so one adapter can run the widths the
    /// others use.
    pub fn with_workgroup_size(
        params: PhysicsParams,
        choice: AdapterChoice,
        wg: Option<u32>,
    ) -> Result<Self> {
        let adapter = best_adapter(choice)?;
        let ai = adapter.get_info();
        let chosen = wg;
        let wg = wg.unwrap_or(workgroup_size(ai.device_type));
        if !(1..=MAX_DISCS as u32).contains(&wg) {
            return Err(Error::Simulator(format!(
                "a workgroup of {wg} invocations is outside 1..={MAX_DISCS}"
            )));
        }
        let limits = adapter.limits();
        let desc = wgpu::DeviceDescriptor {
            label: Some("phpush"),
            required_limits: limits.clone(),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc))
            .map_err(|e| Error::Simulator(format!("cannot open {}: {e}", ai.name)))?;
        let lost = Arc::new(AtomicBool::new(false));
        let flag = lost.clone();
        device.set_device_lost_callback(move |_, _| flag.store(true, Ordering::SeqCst));
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("push_sim"),
            source: wgpu::ShaderSource::Wgsl(super::PUSH_SIM_WGSL.into()),
        });
        let layout = bind_group_layout(&device);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("push_sim"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let constants = [("WG", f64::from(wg))];
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("push_sim"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &constants,
                ..Default::default()
            },
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Simulator(format!(
                "the WGSL pipeline failed on {}: {e}",
                ai.name
            )));
        }
        let mut adapter = format!("{} ({:?}, {:?})", ai.name, ai.device_type, ai.backend);
        if chosen.is_some() {
            adapter.push_str(&format!(", workgroups of {wg}"));
        }
        let info = BackendInfo {
            kind: crate::sim::BackendKind::Gpu,
            adapter,
            reason: String::new(),
        };
        Ok(GpuSim {
            params,
            info,
            device_type: ai.device_type,
            lost,
            said_offloaded: AtomicBool::new(false),
            resumes: std::sync::atomic::AtomicUsize::new(0),
            cpu_copy_jobs: std::sync::atomic::AtomicUsize::new(0),
            on_device: AtomicU64::new(0),
            on_cpu_copy: AtomicU64::new(0),
            timing: Mutex::new((0.0, 0)),
            max_jobs: std::sync::atomic::AtomicUsize::new(usize::MAX),
            loop_cap: std::sync::atomic::AtomicU32::new(0),
            device: Mutex::new(Device {
                device,
                queue,
                pipeline,
                layout,
                limits,
                buffers: None,
            }),
        })
    }

    /// The adapter's kind: `Cpu` for a software one such as lavapipe.
    pub fn device_type(&self) -> wgpu::DeviceType {
        self.device_type
    }

    /// Whether the kernel is sent `job`: it must fit a workgroup. Other jobs
    /// run on the CPU copy, as do those with a substep that alone passes
    /// llvmpipe's loop limit ([`GpuSim::cpu_copy_jobs`]).
    pub fn runs_on_device(&self, job: &Job) -> bool {
        job.start.obstacles.len() < MAX_DISCS
    }

    /// How many times so far a dispatch went on with a job that the one
    /// before paused at its bound (`PhysicsParams::dispatch_substeps`, or
    /// llvmpipe's loop limit).
    pub fn resumes(&self) -> usize {
        self.resumes.load(Ordering::Relaxed)
    }

    /// How many jobs sent to the device so far the CPU copy finished: one of
    /// their substeps alone needs more loops than llvmpipe allows an
    /// invocation, so no dispatch could go on with it.
    pub fn cpu_copy_jobs(&self) -> usize {
        self.cpu_copy_jobs.load(Ordering::Relaxed)
    }

    /// Splits batches into dispatches of at most `n` jobs, as a device with
    /// smaller buffer limits would. For tests of the split.
    pub fn limit_jobs_per_dispatch(&self, n: usize) {
        self.max_jobs.store(n.max(1), Ordering::SeqCst);
    }

    /// Pauses every job whose loops in a dispatch would pass `n`, as
    /// llvmpipe's limit does at a larger one, for the next dispatch to go on
    /// from there; 0 restores the adapter's own limit. For tests of the
    /// pause and resume.
    pub fn limit_loops(&self, n: u32) {
        self.loop_cap.store(n, Ordering::SeqCst);
    }

    /// Marks the device lost, as a driver reset would: every later batch
    /// fails with a clear error. For fault-injection tests.
    pub fn inject_device_loss(&self) {
        self.lost.store(true, Ordering::SeqCst);
    }

    fn pack(&self, jobs: &[Job]) -> Packed {
        let mut p = Packed {
            jobs: Vec::with_capacity(jobs.len()),
            discs: Vec::with_capacity(jobs.iter().map(|j| j.start.obstacles.len() + 1).sum()),
            waypoints: Vec::with_capacity(jobs.iter().map(|j| j.path.len()).sum()),
        };
        for j in jobs {
            let s = j.scene;
            let grasp = j.grasp;
            let f = |v: DVec2| [v.x as f32, v.y as f32];
            let first = p.discs.len();
            p.discs.extend(crate::sim::present_discs(j.start).map(f));
            p.jobs.push(GpuJob {
                disc_offset: first as u32,
                n_discs: (p.discs.len() - first) as u32,
                wp_offset: p.waypoints.len() as u32,
                n_wp: j.path.len() as u32,
                radius: s.object_radius as f32,
                arm_radius: s.arm.radius as f32,
                depth: s.shelf.depth as f32,
                width: s.shelf.width as f32,
                heading_x: j.heading.x as f32,
                heading_y: j.heading.y as f32,
                arm_len: arm_length(s) as f32,
                outside_x: outside_x(s) as f32,
                friction: j.physics.apply(&self.params).contact_friction as f32,
                held: grasp
                    .and_then(|g| crate::sim::disc_slot(j.start, g.object))
                    .map_or(NO_DISC, |k| k as u32),
                grasp_wp: grasp.map_or(0, |g| g.at as u32),
                lateral: grasp.map_or(0.0, |g| g.lateral as f32),
                grasp_gap: grasp.map_or(0.0, |g| g.gap as f32),
            });
            p.waypoints.extend(j.path.iter().copied().map(f));
        }
        p
    }

    /// Largest number of jobs of this batch shape one dispatch can hold.
    fn chunk_len(&self, jobs: &[Job], limits: &wgpu::Limits) -> usize {
        let per_job = jobs
            .iter()
            .map(|j| 8 * (j.start.obstacles.len() + 1).max(j.path.len()) + 48)
            .max()
            .unwrap_or(64) as u64;
        let cap = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let by_memory = (cap / per_job).max(1) as usize;
        by_memory
            .min(MAX_GROUPS as usize * MAX_GROUPS as usize)
            .min(self.max_jobs.load(Ordering::SeqCst))
    }

    fn check_lost(&self) -> Result<()> {
        if self.lost.load(Ordering::SeqCst) {
            return Err(Error::Simulator(format!(
                "the GPU device was lost ({})",
                self.info.adapter
            )));
        }
        Ok(())
    }

    fn run_chunk(&self, dev: &mut Device, jobs: &[Job]) -> Result<Vec<Outcome>> {
        self.check_lost()?;
        let packed = self.pack(jobs);
        let scope = dev.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let inner = dev.device.push_error_scope(wgpu::ErrorFilter::Validation);
        if !dev.buffers.as_ref().is_some_and(|b| b.fit(&packed)) {
            dev.buffers = Some(Buffers::new(&dev.device, &dev.layout, &packed));
        }
        let n = packed.jobs.len() as u32;
        let dispatch_x = n.clamp(1, MAX_GROUPS);
        let mut params = GpuParams {
            n_jobs: n,
            iterations: self.params.iterations,
            max_step: self.params.max_step as f32,
            dispatch_x,
            resume: 0,
            jam_depth: self.params.jam_depth as f32,
            jam_iterations: self.params.jam_iterations,
            loop_limit: match self.loop_cap.load(Ordering::SeqCst) {
                0 if self.device_type == wgpu::DeviceType::Cpu => {
                    (super::LLVMPIPE_LOOP_LIMIT / 2) as u32
                }
                cap => cap,
            },
            substep_limit: self.params.dispatch_substeps,
            centre_slip: self.params.centre_slip() as f32,
            grip: self.params.grip() as f32,
        };
        {
            let b = buffers(dev)?;
            dev.queue
                .write_buffer(&b.job_buf, 0, bytemuck::cast_slice(&packed.jobs));
            dev.queue
                .write_buffer(&b.discs_in, 0, bytemuck::cast_slice(&packed.discs));
            dev.queue
                .write_buffer(&b.wp_buf, 0, bytemuck::cast_slice(&packed.waypoints));
        }
        let disc_bytes = (packed.discs.len() * 8) as u64;
        let result_bytes = (packed.jobs.len() * std::mem::size_of::<GpuResult>()) as u64;
        // Where each job stood before the last dispatch: a paused job that
        // has not moved on cannot, since one substep alone passes the
        // dispatch's bound.
        let mut before: Vec<(u32, u32, u32)> = vec![(0, 1, 0); packed.jobs.len()];
        let mut results = dispatch(dev, &params, disc_bytes, result_bytes)?;
        loop {
            let mut going = 0;
            for (res, was) in results.iter().zip(before.iter_mut()) {
                let now = (res.resume_wp, res.resume_step, res.executed);
                if res.flags & flags::PAUSED != 0 && now != *was {
                    going += 1;
                }
                *was = now;
            }
            if going == 0 {
                break;
            }
            self.resumes.fetch_add(going, Ordering::Relaxed);
            params.resume = 1;
            results = dispatch(dev, &params, disc_bytes, result_bytes)?;
        }
        let b = buffers(dev)?;
        let discs: Vec<[f32; 2]> = read_back(&dev.device, &b.discs_read, disc_bytes)?;
        for s in [inner, scope] {
            if let Some(e) = pollster::block_on(s.pop()) {
                return Err(Error::Simulator(format!(
                    "GPU error on {}: {e}",
                    self.info.adapter
                )));
            }
        }
        self.check_lost()?;
        // At the kernel's goal of 3e8 substeps/s a rollout takes about 1 µs
        // of GPU; checking its end state takes a third of that on one core
        // (benches/sim_batch.rs, host_check), so the check runs on every core.
        Ok(jobs
            .par_iter()
            .zip(&packed.jobs)
            .zip(&results)
            .map(|((job, gj), res)| {
                let d = &discs[gj.disc_offset as usize..(gj.disc_offset + gj.n_discs) as usize];
                if res.flags & flags::PAUSED != 0 {
                    return self.finish_on_cpu_copy(job, d, res);
                }
                self.on_device
                    .fetch_add(res.executed as u64, Ordering::Relaxed);
                let discs = d.iter().map(|p| DVec2::new(p[0] as f64, p[1] as f64));
                let end = crate::sim::config_from_discs(job.start, discs);
                let held =
                    (res.holding != 0).then(|| DVec2::new(res.held_x as f64, res.held_y as f64));
                let mut out = Outcome::from_run(job, end, res.substeps as u64, held);
                out.executed_substeps = res.executed as u64;
                out.non_finite |= res.flags & flags::NON_FINITE != 0;
                out.jammed = res.flags & flags::JAMMED != 0;
                out
            })
            .collect())
    }

    /// The rest of a job the device paused and cannot go on with, on the
    /// CPU copy, from the state it paused in.
    fn finish_on_cpu_copy(&self, job: &Job, discs: &[[f32; 2]], res: &GpuResult) -> Outcome {
        if self.cpu_copy_jobs.fetch_add(1, Ordering::Relaxed) == 0 {
            crate::log::note(
                "gpu",
                "a substep of a job needs more loops than llvmpipe allows; such jobs go on from there on the CPU copy of the kernel (said once)",
            );
        }
        let cpu = crate::sim::QuasiStaticSim {
            params: self.params,
        };
        let from = crate::sim::quasi_static::Resume {
            discs: discs.iter().map(|p| glam::Vec2::new(p[0], p[1])).collect(),
            segment: res.resume_wp as usize,
            step: res.resume_step,
            substeps: res.substeps as u64,
            executed: res.executed as u64,
            held: job
                .grasp
                .and_then(|g| crate::sim::disc_slot(job.start, g.object))
                .filter(|_| res.holding != 0)
                .map(|slot| (slot, glam::Vec2::new(res.held_x, res.held_y))),
        };
        let out = cpu.resume(job, from);
        self.on_device
            .fetch_add(res.executed as u64, Ordering::Relaxed);
        self.on_cpu_copy.fetch_add(
            out.executed_substeps - res.executed as u64,
            Ordering::Relaxed,
        );
        out
    }

    fn count_on_cpu_copy<'o>(&self, outs: impl Iterator<Item = &'o Outcome>) {
        let n: u64 = outs.map(|o| o.executed_substeps).sum();
        self.on_cpu_copy.fetch_add(n, Ordering::Relaxed);
    }

    /// Says once that `big` of `total` jobs run on the CPU copy.
    fn note_offloaded(&self, big: usize, total: usize) {
        if big > 0 && !self.said_offloaded.swap(true, Ordering::SeqCst) {
            crate::log::note(
                "gpu",
                format!(
                    "{big} of {total} jobs have more than 255 obstacles; they run on the CPU copy of the kernel (said once)"
                ),
            );
        }
    }

    /// One batch: jobs the kernel can run go to the device in as few
    /// dispatches as its limits allow, the rest to the CPU copy.
    fn run_batch(&self, jobs: &[Job]) -> Result<Vec<Outcome>> {
        let mut dev = self.device.lock().map_err(|_| {
            Error::Simulator("the GPU context is poisoned by an earlier panic".into())
        })?;
        let (small, big): (Vec<usize>, Vec<usize>) =
            (0..jobs.len()).partition(|&i| self.runs_on_device(&jobs[i]));
        self.note_offloaded(big.len(), jobs.len());
        let mut out: Vec<Option<Outcome>> = vec![None; jobs.len()];
        // Jobs are a few references each, so picking them copies no state.
        let picked: Vec<Job> = small.iter().map(|&i| jobs[i]).collect();
        let chunk = self.chunk_len(&picked, &dev.limits);
        let mut k = 0;
        for part in picked.chunks(chunk.max(1)) {
            for o in self.run_chunk(&mut dev, part)? {
                out[small[k]] = Some(o);
                k += 1;
            }
        }
        let cpu = crate::sim::QuasiStaticSim {
            params: self.params,
        };
        let done: Vec<Outcome> = big.par_iter().map(|&i| cpu.rollout(&jobs[i])).collect();
        self.count_on_cpu_copy(done.iter());
        for (i, o) in big.into_iter().zip(done) {
            out[i] = Some(o);
        }
        Ok(out.into_iter().flatten().collect())
    }
}

impl Simulator for GpuSim {
    fn info(&self) -> BackendInfo {
        self.info.clone()
    }

    fn device_split(&self) -> Option<crate::sim::DeviceSplit> {
        Some(crate::sim::DeviceSplit {
            device: self.on_device.load(Ordering::Relaxed),
            cpu_copy: self.on_cpu_copy.load(Ordering::Relaxed),
        })
    }

    /// A PHIS layer stays one dispatch unless the average time per job says
    /// it would take more than half the time left before `deadline`; then
    /// it goes in shrinking parts, and the jobs the deadline cuts off come
    /// back `None`. With no batch timed yet, a few jobs go first to time one.
    fn run_within(
        &self,
        jobs: &[Job],
        deadline: std::time::Instant,
    ) -> Result<Vec<Option<Outcome>>> {
        // Jobs too big for the device run on the CPU copy, which checks the
        // deadline inside each rollout.
        let (small, big): (Vec<usize>, Vec<usize>) =
            (0..jobs.len()).partition(|&i| self.runs_on_device(&jobs[i]));
        if !big.is_empty() {
            self.note_offloaded(big.len(), jobs.len());
            let cpu = crate::sim::QuasiStaticSim {
                params: self.params,
            };
            let picked: Vec<Job> = small.iter().map(|&i| jobs[i]).collect();
            let on_device = self.run_within(&picked, deadline)?;
            let on_cpu: Vec<Option<Outcome>> = big
                .par_iter()
                .map(|&i| cpu.rollout_until(&jobs[i], Some(deadline)))
                .collect();
            self.count_on_cpu_copy(on_cpu.iter().flatten());
            let mut out = vec![None; jobs.len()];
            for (i, o) in small.into_iter().zip(on_device) {
                out[i] = o;
            }
            for (i, o) in big.into_iter().zip(on_cpu) {
                out[i] = o;
            }
            return Ok(out);
        }
        const PROBE: usize = 32;
        let mut out: Vec<Option<Outcome>> = Vec::with_capacity(jobs.len());
        while out.len() < jobs.len() {
            let Some(left) = deadline.checked_duration_since(std::time::Instant::now()) else {
                break;
            };
            // Half of what seems to fit: a dispatch that runs twice as slow
            // as the average still ends by the deadline, and the rest of the
            // time goes to smaller ones.
            let fit = match self.timing.lock().map(|t| *t) {
                Ok((seconds, jobs)) if jobs > 0 => {
                    (0.5 * left.as_secs_f64() / (seconds / jobs as f64)) as usize
                }
                _ => PROBE,
            };
            let part = &jobs[out.len()..(out.len() + fit).min(jobs.len())];
            if part.is_empty() {
                break;
            }
            out.extend(self.run(part)?.into_iter().map(Some));
        }
        out.resize(jobs.len(), None);
        Ok(out)
    }

    /// `GpuSim::run_batch`, timed for `run_within`.
    fn run(&self, jobs: &[Job]) -> Result<Vec<Outcome>> {
        let started = std::time::Instant::now();
        let out = self.run_batch(jobs)?;
        if let Ok(mut t) = self.timing.lock() {
            t.0 += started.elapsed().as_secs_f64();
            t.1 += jobs.len() as u64;
        }
        Ok(out)
    }
}

fn buffers(dev: &Device) -> Result<&Buffers> {
    dev.buffers
        .as_ref()
        .ok_or_else(|| Error::Simulator("GPU buffers missing".into()))
}

/// One dispatch of the uploaded jobs with `params`: the kernel, the copies
/// of the discs and results for readback, and the results read.
fn dispatch(
    dev: &Device,
    params: &GpuParams,
    disc_bytes: u64,
    result_bytes: u64,
) -> Result<Vec<GpuResult>> {
    let b = buffers(dev)?;
    dev.queue
        .write_buffer(&b.params, 0, bytemuck::bytes_of(params));
    let groups_y = params.n_jobs.div_ceil(params.dispatch_x).max(1);
    let mut enc = dev.device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("push_sim"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&dev.pipeline);
        pass.set_bind_group(0, &b.bind_group, &[]);
        pass.dispatch_workgroups(params.dispatch_x, groups_y, 1);
    }
    enc.copy_buffer_to_buffer(&b.discs_out, 0, &b.discs_read, 0, disc_bytes);
    enc.copy_buffer_to_buffer(&b.results, 0, &b.results_read, 0, result_bytes);
    dev.queue.submit(Some(enc.finish()));
    read_back(&dev.device, &b.results_read, result_bytes)
}
