//! The Keepaway workloads shared by `benches/keepaway.rs` and `examples/bench_summary.rs`:
//! hand-coded 4v3 play one simulated second at a time, and one Value-Addition decision
//! of a 6v5 keeper from a 3v2 source over all 100 mappings, by the pool's static term plan
//! (the default) or, with mappings that name no quantities, by the per-decision term cache.

use rand_core::SeedableRng;
use td_transfer::Xoshiro256PlusPlus;
use td_transfer::error::Error;
use td_transfer::keepaway::mapping::{KeepawayMapping, mapping_pool};
use td_transfer::keepaway::{Keepaway, KeepawayConfig, KeeperPolicy, Perception, Step};
use td_transfer::mapping::{InterTaskMapping, StateMapping};
use td_transfer::transfer::{Criterion, Transfer, TransferMethod};
use td_transfer_lab::keepaway::run::{KeeperSource, SourceTable, freeze, term_tables, train};

/// 4v3 on 25 × 25 m with the hand-coded keepers under a perception model, episodes
/// restarted as they end.
pub struct HandCoded4v3 {
    sim: Keepaway,
    rng: Xoshiro256PlusPlus,
}

impl HandCoded4v3 {
    pub fn new(perception: Perception) -> Self {
        let config = KeepawayConfig::new(4, 3)
            .with_policy(KeeperPolicy::HandCoded)
            .with_perception(perception);
        let mut sim = Keepaway::new(config).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        sim.reset(&mut rng);
        Self { sim, rng }
    }

    /// Ten cycles: one simulated second.
    pub fn one_second(&mut self) -> u32 {
        for _ in 0..10 {
            if let Step::Ended(_) = self.sim.step(&mut self.rng).unwrap() {
                self.sim.reset(&mut self.rng);
            }
        }
        self.sim.cycle()
    }
}

/// A keepaway mapping that names no quantities ([`StateMapping::variable_id`] is `None`),
/// so that Value-Addition over a pool of them has no term plan and takes the term cache:
/// the algorithm the plan replaced, as a baseline.
#[derive(Clone, Copy)]
pub struct Unplanned(pub KeepawayMapping);

impl StateMapping for Unplanned {
    fn target_len(&self) -> usize {
        self.0.target_len()
    }

    fn source_len(&self) -> usize {
        self.0.source_len()
    }

    fn map_state(&self, target: &[f64], source: &mut [f64]) -> Result<(), Error> {
        self.0.map_state(target, source)
    }
}

/// A 3v2 source trained for 300 episodes (32 tilings per variable, 2^18 weights) and the
/// 100 mappings from 6v5, with 1024 target positions (holder first) recorded from
/// hand-coded 6v5 play.
pub struct Decision6v5 {
    pub source: KeeperSource,
    pub pool: Vec<InterTaskMapping<KeepawayMapping>>,
    /// The same pool without quantity ids.
    pub unplanned: Vec<InterTaskMapping<Unplanned>>,
    pub positions: Vec<Vec<f64>>,
}

impl Decision6v5 {
    pub fn new() -> Self {
        let (_, agents) = train(KeepawayConfig::new(3, 2), 300, 7).unwrap();
        let source = freeze(&agents, 3, 2, None).unwrap().swap_remove(0);
        let pool: Vec<_> = mapping_pool((6, 5), (3, 2))
            .unwrap()
            .iter()
            .copied()
            .collect();
        assert_eq!(pool.len(), 100);
        let unplanned = pool
            .iter()
            .map(|m| InterTaskMapping::new(Unplanned(m.state), m.action))
            .collect();
        let config = KeepawayConfig::new(6, 5).with_policy(KeeperPolicy::HandCoded);
        let mut sim = Keepaway::new(config).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        sim.reset(&mut rng);
        let mut positions = Vec::new();
        while positions.len() < 1024 {
            if let Step::Ended(_) = sim.step(&mut rng).unwrap() {
                sim.reset(&mut rng);
                continue;
            }
            let mut p = vec![0.0; 22];
            sim.positions(0, &mut p).unwrap();
            positions.push(p);
        }
        Self {
            source,
            pool,
            unplanned,
            positions,
        }
    }

    /// Value-Addition with the mean criterion over the pool, by its term plan.
    pub fn transfer(
        &self,
    ) -> Transfer<&KeeperSource, &[InterTaskMapping<KeepawayMapping>], KeepawayMapping> {
        Transfer::new(
            TransferMethod::ValueAddition(Criterion::MeanQ),
            &self.source,
            &self.pool[..],
        )
        .unwrap()
    }

    /// Value-Addition with the mean criterion over the pool, by the term cache.
    pub fn transfer_unplanned(
        &self,
    ) -> Transfer<&KeeperSource, &[InterTaskMapping<Unplanned>], Unplanned> {
        Transfer::new(
            TransferMethod::ValueAddition(Criterion::MeanQ),
            &self.source,
            &self.unplanned[..],
        )
        .unwrap()
    }

    /// The source with its terms tabulated, as the experiments read it.
    pub fn table(&self) -> SourceTable<'_> {
        term_tables(std::slice::from_ref(&self.source))
            .unwrap()
            .swap_remove(0)
    }

    /// Value-Addition with the mean criterion over the pool, from `table`, by the plan.
    pub fn transfer_from<'a>(
        &'a self,
        table: &'a SourceTable<'a>,
    ) -> Transfer<&'a SourceTable<'a>, &'a [InterTaskMapping<KeepawayMapping>], KeepawayMapping>
    {
        Transfer::new(
            TransferMethod::ValueAddition(Criterion::MeanQ),
            table,
            &self.pool[..],
        )
        .unwrap()
    }

    /// Value-Addition with the mean criterion over the pool, from `table`, by the term
    /// cache (the experiments' decision before the plan).
    pub fn transfer_from_unplanned<'a>(
        &'a self,
        table: &'a SourceTable<'a>,
    ) -> Transfer<&'a SourceTable<'a>, &'a [InterTaskMapping<Unplanned>], Unplanned> {
        Transfer::new(
            TransferMethod::ValueAddition(Criterion::MeanQ),
            table,
            &self.unplanned[..],
        )
        .unwrap()
    }
}
