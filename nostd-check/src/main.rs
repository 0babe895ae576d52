//! A bare-metal binary that runs a few Mountain Car 3D Sarsa(λ) steps with static storage.
#![no_std]
#![no_main]

use core::panic::PanicInfo;
use rand_core::SeedableRng;
use td_transfer::mountain_car::MountainCar3D;
use td_transfer::tiles::{HashedTiles, JointTiling};
use td_transfer::{Observation, SarsaConfig, SarsaLambda, Xoshiro256PlusPlus};

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}

/// Entry point for a linker script; returns the steps of one short episode.
#[unsafe(no_mangle)]
pub extern "C" fn td_transfer_nostd_entry() -> u32 {
    let mut config = SarsaConfig::new(MountainCar3D::ACTIONS, 4);
    config.alpha = 0.2;
    // The default (lazy) traces need 4 tiles · 90 decisions of capacity.
    let mut agent: SarsaLambda<[f64; 1024], [u32; 1024], 360> =
        match SarsaLambda::new(config, [0.0; 1024], [0; 1024]) {
            Ok(a) => a,
            Err(_) => return 0,
        };
    let (Ok(tiling), Ok(mut hash), Ok(mut env)) = (
        JointTiling::new(4),
        HashedTiles::new(10),
        MountainCar3D::new(50),
    ) else {
        return 0;
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut features = [0u32; 20];
    let obs = MountainCar3D::tile_inputs(env.reset());
    if tiling
        .action_tiles(&mut hash, &obs, 5, &mut features)
        .is_err()
    {
        return 0;
    }
    let Ok(mut action) = agent.start_episode(Observation::new(&features), &mut rng) else {
        return 0;
    };
    loop {
        let Ok(t) = env.step(action) else { return 0 };
        let obs = MountainCar3D::tile_inputs(t.observation);
        if tiling
            .action_tiles(&mut hash, &obs, 5, &mut features)
            .is_err()
        {
            return 0;
        }
        if t.terminated || t.truncated {
            let _ = agent.truncate_episode(t.reward, 1, Observation::new(&features), &mut rng);
            return env.steps();
        }
        match agent.step(t.reward, 1, Observation::new(&features), &mut rng) {
            Ok(a) => action = a,
            Err(_) => return 0,
        }
    }
}
