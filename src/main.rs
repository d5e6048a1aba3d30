//! The `rapier-dem` command-line tool: `forces`, `run`, `record`, `bench`, `export-lammps` on
//! JSON scenes.

use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use rapier_dem::app::{cli, run::Engine};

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
        /// Scene file.
        scene: String,
    },
    /// Forces, energy and work of a list of states, springs and work carried from one to the
    /// next as over time steps (the LAMMPS-develop oracle's sequence format; one JSON object).
    Sequence {
        /// Sequence file: {"scene", "states", "setup_first"}.
        file: String,
    },
    /// Integrate the scene and print snapshots (one JSON object).
    Run {
        /// Scene file.
        scene: String,
        /// Integrator.
        #[arg(long, value_enum, default_value = "kernel")]
        engine: EngineArg,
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
    },
}

fn main() -> ExitCode {
    let args = Args::parse();
    let result = match args.command {
        Command::Forces { scene } => cli::forces(&scene),
        Command::Sequence { file } => cli::sequence(&file),
        Command::Run { scene, engine } => cli::run(&scene, engine.into()),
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
        } => cli::record(&scene, engine.into(), &out, every),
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
