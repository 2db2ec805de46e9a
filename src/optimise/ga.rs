//! The paper's genetic algorithm: real-valued yaw genes, tournament selection, blend
//! crossover, Gaussian mutation and elitism, one batched evaluation per generation.
//!
//! All random draws happen on the calling thread from one ChaCha8 stream in a fixed order,
//! and evaluation results do not depend on batching, so a seed gives the same run whatever
//! the thread count.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use super::Search;
use crate::error::{Error, Result};
use crate::limits;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaSettings {
    /// Individuals per generation (P).
    pub population: usize,
    /// Generations after the initial one (G).
    pub generations: usize,
    /// Probability that a pair of parents is crossed (0.7 in the paper).
    pub crossover: f64,
    /// Probability that an offspring is mutated (0.1 in the paper's test runs, 0.5 for data).
    pub mutation: f64,
    /// Within a mutated offspring, the probability that each gene is perturbed.
    pub gene_mutation: f64,
    /// Standard deviation of a gene's perturbation, as a fraction of the bound range.
    pub mutation_sigma: f64,
    /// Contestants per tournament.
    pub tournament: usize,
    /// Best individuals copied unchanged into the next generation.
    pub elite: usize,
    pub seed: u64,
}

impl Default for GaSettings {
    fn default() -> Self {
        GaSettings {
            population: 200,
            generations: 500,
            crossover: 0.7,
            mutation: 0.1,
            gene_mutation: 0.2,
            mutation_sigma: 0.1,
            tournament: 3,
            elite: 2,
            seed: 1,
        }
    }
}

impl GaSettings {
    pub fn validate(&self) -> Result<()> {
        limits::check_count(
            "population",
            self.population as u64,
            2,
            limits::MAX_POPULATION,
        )?;
        limits::check_count(
            "generations",
            self.generations as u64,
            0,
            limits::MAX_GENERATIONS,
        )?;
        for (name, p) in [
            ("crossover", self.crossover),
            ("mutation", self.mutation),
            ("gene_mutation", self.gene_mutation),
        ] {
            limits::PROBABILITY.check(name, p)?;
        }
        limits::NON_NEGATIVE.check("mutation_sigma", self.mutation_sigma)?;
        limits::check_count(
            "tournament",
            self.tournament as u64,
            1,
            self.population as u64,
        )?;
        if self.elite >= self.population {
            return Err(Error::invalid(
                "elite",
                format!("{} must be smaller than the population", self.elite),
            ));
        }
        Ok(())
    }
}

pub(super) fn run(
    search: &mut Search<'_>,
    s: &GaSettings,
    warm_start: Option<&[f64]>,
) -> Result<()> {
    let n = search.n_turbines();
    let free = search.free().to_vec();
    let (lo, hi) = search.bounds();
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let jitter = Normal::new(0.0, (s.mutation_sigma * (hi - lo)).max(f64::MIN_POSITIVE))
        .expect("finite, positive sigma");

    // Generation 0: the warm start (if any), the rest uniform in the bounds.
    let mut pop = Vec::with_capacity(s.population * n);
    for k in 0..s.population {
        let mut row = search.rest();
        match warm_start {
            Some(seed) if k == 0 => row.copy_from_slice(seed),
            _ => {
                for &i in &free {
                    row[i] = rng.gen_range(lo..=hi);
                }
            }
        }
        search.legalise(&mut row);
        pop.extend(row);
    }
    let mut fitness = search.evaluate(&pop, 0)?;
    search.mark_step();
    if fitness.len() < s.population || free.is_empty() {
        return Ok(());
    }

    let children = s.population - s.elite;
    let mut next = Vec::with_capacity(s.population * n);
    for generation in 1..=s.generations {
        if search.exhausted() {
            break;
        }
        // Elites by fitness (ties keep population order, so runs are reproducible).
        let mut rank: Vec<usize> = (0..s.population).collect();
        rank.sort_by(|&a, &b| fitness[b].total_cmp(&fitness[a]));
        next.clear();
        for &e in &rank[..s.elite] {
            next.extend_from_slice(&pop[e * n..(e + 1) * n]);
        }
        let mut offspring = Vec::with_capacity(children * n);
        for _ in 0..children {
            let winner = (0..s.tournament)
                .map(|_| rng.gen_range(0..s.population))
                .reduce(|a, b| if fitness[b] > fitness[a] { b } else { a })
                .expect("at least one contestant");
            offspring.extend_from_slice(&pop[winner * n..(winner + 1) * n]);
        }
        // Blend crossover (BLX-0.5) of consecutive pairs.
        for pair in offspring.chunks_mut(2 * n) {
            if pair.len() < 2 * n || rng.gen::<f64>() >= s.crossover {
                continue;
            }
            let (a, b) = pair.split_at_mut(n);
            for &i in &free {
                let (x, y) = (a[i], b[i]);
                let (min, max) = (x.min(y), x.max(y));
                let spread = 0.5 * (max - min);
                a[i] = rng.gen_range(min - spread..=max + spread).clamp(lo, hi);
                b[i] = rng.gen_range(min - spread..=max + spread).clamp(lo, hi);
            }
        }
        for child in offspring.chunks_mut(n) {
            if rng.gen::<f64>() < s.mutation {
                for &i in &free {
                    if rng.gen::<f64>() < s.gene_mutation {
                        child[i] = (child[i] + jitter.sample(&mut rng)).clamp(lo, hi);
                    }
                }
            }
        }
        let child_fitness = search.evaluate(&offspring, generation)?;
        if child_fitness.len() < children {
            break; // budget exhausted mid-generation; the search kept the best so far
        }
        let elite_fitness: Vec<f64> = rank[..s.elite].iter().map(|&e| fitness[e]).collect();
        next.extend_from_slice(&offspring);
        std::mem::swap(&mut pop, &mut next);
        fitness = elite_fitness.into_iter().chain(child_fitness).collect();
        search.mark_step();
    }
    Ok(())
}
