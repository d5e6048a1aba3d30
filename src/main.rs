//! The `rapier-dem` command-line tool: `forces`, `run`, `record`, `bench`, `export-lammps` on
//! JSON scenes, `import-lammps` (and `forces`/`run`) on LAMMPS data files.

use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use rapier_dem::app::{cli, import::LammpsInputs, run::Engine};

#[derive(Parser)]
#[command(
    name = "rapier-dem",
    version,
    about = "DEM rounded polygons: LAMMPS-exact kernel and Rapier plugin"
)]
struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum EngineArg {
    /// The standalone kernel integrator (Richardson rotation, as LAMMPS).
    Kernel,
    /// Rapier's PhysicsPipeline (rapier2d-f64) with the DEM hook.
    Rapier,
    /// Rapier's PhysicsPipeline (rapier2d, f32) with the DEM hook.
    #[value(name = "rapier-f32")]
    RapierF32,
}

impl From<EngineArg> for Engine {
    fn from(e: EngineArg) -> Self {
        match e {
            EngineArg::Kernel => Engine::Kernel,
            EngineArg::Rapier => Engine::Rapier,
            EngineArg::RapierF32 => Engine::RapierF32,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum RotationArg {
    /// LAMMPS's Richardson rotation, set after each Rapier step.
    Richardson,
    /// Rapier's own rotation rule.
    Rapier,
}

#[derive(Subcommand)]
enum Command {
    /// Contact forces, torques and pair energy of the state as given (one JSON object).
    Forces {
        /// Scene file, or a LAMMPS data file (with --in or --params).
        scene: String,
        #[command(flatten)]
        lammps: LammpsArgs,
    },
    /// Forces, energy and work of a list of states, springs and work carried from one to the
    /// next as over time steps (the LAMMPS-develop oracle's sequence format; one JSON object).
    Sequence {
        /// Sequence file: {"scene", "states", "setup_first"}.
        file: String,
    },
    /// Integrate the scene and print snapshots (one JSON object).
    Run {
        /// Scene file, or a LAMMPS data file (with --in or --params).
        scene: String,
        /// Integrator.
        #[arg(long, value_enum, default_value = "kernel")]
        engine: EngineArg,
        #[command(flatten)]
        lammps: LammpsArgs,
        #[command(flatten)]
        long: LongRunArgs,
    },
    /// Convert a LAMMPS data file (atom_style body rounded/polygon) to a scene (stdout or -o).
    #[command(name = "import-lammps")]
    ImportLammps {
        /// LAMMPS data file.
        data: String,
        #[command(flatten)]
        lammps: LammpsArgs,
        /// Force law (default: lammps-2025, or lammps-develop for `pair_style ... history`).
        #[arg(long, value_name = "M")]
        model: Option<String>,
        /// Output scene file (default: stdout).
        #[arg(short = 'o', long = "out", value_name = "SCENE.json")]
        out: Option<String>,
    },
    /// Time a run: body-steps/s, pair evaluations/s, the time split and peak memory.
    Bench {
        /// Scene file.
        scene: String,
        /// Integrator.
        #[arg(long, value_enum, default_value = "kernel")]
        engine: EngineArg,
        /// Threads of the kernel's pair loop (feature `parallel`).
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Steps to run (default: the scene's `steps`).
        #[arg(long)]
        steps: Option<u64>,
        /// Rotation rule of the Rapier engines: LAMMPS's Richardson update (default) or
        /// Rapier's own (cheaper: no rotation written back each step).
        #[arg(long, value_enum, default_value = "richardson")]
        rotation: RotationArg,
    },
    /// Write the scene as a LAMMPS data file + input script (DIR/data.scene, DIR/in.scene).
    #[command(name = "export-lammps")]
    ExportLammps {
        /// Scene file (model "lammps-2025").
        scene: String,
        /// Output directory (created if missing).
        dir: String,
        /// Steps to run (default: the scene's `steps`).
        #[arg(long)]
        steps: Option<u64>,
        /// Write the scene with this law instead of its own (`lammps-develop` exports a
        /// `fraige` scene as the rewritten LAMMPS law, without the project's corrections).
        #[arg(long, value_name = "MODEL")]
        model: Option<String>,
    },
    /// A long run of a scene (e.g. benches/soak/pile_1000.json): finiteness, resident
    /// memory at step 1,000 and at the end, drift of KE + PE + PE_gravity - w_ja - w_diss.
    Soak(SoakArgs),
    /// Integrate the scene as `run` does and write a Rerun recording (.rrd).
    #[cfg(feature = "rerun")]
    Record {
        /// Scene file.
        scene: String,
        /// Integrator.
        #[arg(long, value_enum, default_value = "kernel")]
        engine: EngineArg,
        /// Output recording.
        #[arg(long)]
        out: String,
        /// Log every K steps (default: the scene's snapshot_every); step 0 and the last step
        /// are always logged.
        #[arg(long, value_name = "K")]
        every: Option<u64>,
        #[command(flatten)]
        long: LongRunArgs,
        /// Write the recording in parts, closing one every F frames (and at every checkpoint):
        /// a killed run loses at most F frames (OUT.rrd, OUT-0001.rrd, ...).
        #[arg(long, value_name = "F")]
        flush_every: Option<u64>,
    },
}

/// Threads, checkpoints and resume of `run` and `record`.
#[derive(clap::Args)]
struct LongRunArgs {
    /// Threads of the pair loop (default 1; the output is bitwise the same for any count).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Write a checkpoint to FILE (atomically: FILE.tmp, then renamed) every K steps.
    #[arg(long, value_name = "FILE", requires = "checkpoint_every")]
    checkpoint: Option<String>,
    /// Steps between checkpoints (with --checkpoint).
    #[arg(long, value_name = "K", requires = "checkpoint")]
    checkpoint_every: Option<u64>,
    /// Go on from this checkpoint of the same run (same scene, engine, steps, dt): the output
    /// is the uninterrupted run's, byte for byte.
    #[arg(long, value_name = "FILE")]
    resume: Option<String>,
}

impl From<LongRunArgs> for cli::LongRun {
    fn from(a: LongRunArgs) -> Self {
        Self {
            threads: a.threads,
            checkpoint: a.checkpoint,
            checkpoint_every: a.checkpoint_every,
            resume: a.resume,
        }
    }
}

/// The options of `rapier-dem soak`.
#[derive(clap::Args)]
struct SoakArgs {
    /// Scene file.
    scene: String,
    /// Integrator.
    #[arg(long, value_enum, default_value = "kernel")]
    engine: EngineArg,
    /// Steps to run (default: the scene's `steps`).
    #[arg(long)]
    steps: Option<u64>,
    /// Energy sampling interval in steps.
    #[arg(long, default_value_t = 100)]
    every: u64,
    /// A progress line on stderr every this many steps (0: none).
    #[arg(long, default_value_t = 0)]
    progress: u64,
}

/// The parameters of a LAMMPS data file given where a scene is expected.
#[derive(clap::Args)]
struct LammpsArgs {
    /// LAMMPS input script of the data file: pair_style, pair_coeff, timestep, fixes, run.
    #[arg(long = "in", value_name = "INPUT")]
    input: Option<String>,
    /// Parameters as JSON (a file, or inline when it starts with `{`): the scene keys params,
    /// pair_coeff, history, model, gravity, dt, steps, snapshot_every, and fixed (atom IDs).
    #[arg(long, value_name = "P")]
    params: Option<String>,
}

impl LammpsArgs {
    fn inputs(self, model: Option<String>) -> LammpsInputs {
        LammpsInputs {
            input: self.input,
            params: self.params,
            model,
        }
    }
}

fn main() -> ExitCode {
    let args = Args::parse();
    let result = match args.command {
        Command::Forces { scene, lammps } => cli::forces(&scene, &lammps.inputs(None)),
        Command::Sequence { file } => cli::sequence(&file),
        Command::Run {
            scene,
            engine,
            lammps,
            long,
        } => cli::run(&scene, engine.into(), &lammps.inputs(None), &long.into()),
        Command::ImportLammps {
            data,
            lammps,
            model,
            out,
        } => cli::import_lammps(&data, &lammps.inputs(model), out.as_deref()),
        Command::Bench {
            scene,
            engine,
            threads,
            steps,
            rotation,
        } => cli::bench(
            &scene,
            engine.into(),
            steps,
            threads,
            matches!(rotation, RotationArg::Rapier),
        ),
        Command::ExportLammps {
            scene,
            dir,
            steps,
            model,
        } => cli::export(&scene, &dir, steps, model.as_deref()),
        #[cfg(feature = "rerun")]
        Command::Record {
            scene,
            engine,
            out,
            every,
            long,
            flush_every,
        } => cli::record(
            &scene,
            engine.into(),
            &out,
            every,
            &long.into(),
            flush_every,
        ),
        Command::Soak(a) => rapier_dem::app::soak::soak_json(
            &a.scene,
            rapier_dem::app::soak::SoakSpec {
                engine: a.engine.into(),
                steps: a.steps,
                every: a.every,
                progress: a.progress,
            },
        ),
    };
    match result {
        Ok(text) => {
            println!("{text}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("rapier-dem: error: {e}");
            ExitCode::from(2)
        }
    }
}
