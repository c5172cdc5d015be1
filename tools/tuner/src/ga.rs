//! A real-coded genetic algorithm: tournament selection, blend crossover (BLX-α),
//! Gaussian mutation clipped to the bounds, and elitism.
//!
//! Reproducibility: the random numbers of generation `g` come from a generator seeded
//! with (seed, g) alone, so a run resumed from its checkpoint of generation `g − 1`
//! continues exactly as an uninterrupted one, and the parallel evaluation order
//! cannot matter (evaluations are deterministic and stored by index).

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

/// One tuned parameter: a `component.variable` path and its search interval.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gene {
    pub path: String,
    pub lo: f64,
    pub hi: f64,
}

/// The algorithm's settings (SPEC §5: population 30, crossover 0.8, mutation 0.3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    pub population: usize,
    pub generations: usize,
    /// Probability that a child is a crossover of two parents rather than a copy.
    pub crossover: f64,
    /// Probability that each gene of a child is mutated.
    pub mutation: f64,
    /// Best individuals copied unchanged into the next generation.
    pub elites: usize,
    /// Tournament size of the parent selection.
    pub tournament: usize,
    /// BLX-α: children are drawn from the parents' interval widened by α on each side.
    pub blend_alpha: f64,
    /// Standard deviation of a mutation, as a fraction of the gene's interval.
    pub mutation_scale: f64,
    pub seed: u64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            population: 30,
            generations: 25,
            crossover: 0.8,
            mutation: 0.3,
            elites: 2,
            tournament: 2,
            blend_alpha: 0.5,
            mutation_scale: 0.1,
            seed: 1,
        }
    }
}

/// The generator for one stage of one generation.
fn rng(seed: u64, generation: usize) -> Pcg64 {
    Pcg64::seed_from_u64(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ generation as u64)
}

/// Generation 0: `first` (e.g. the current defaults, when inside the bounds) and
/// uniform draws within the bounds.
pub fn initial_population(genes: &[Gene], settings: &Settings, first: Option<Vec<f64>>) -> Vec<Vec<f64>> {
    let mut r = rng(settings.seed, usize::MAX);
    let mut population: Vec<Vec<f64>> = first.into_iter().collect();
    while population.len() < settings.population {
        population.push(genes.iter().map(|g| g.lo + (g.hi - g.lo) * r.random::<f64>()).collect());
    }
    population
}

/// Indices sorted by fitness, best (lowest) first; NaN counts as worst.
pub fn ranking(fitness: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..fitness.len()).collect();
    order.sort_by(|&a, &b| {
        let key = |i: usize| if fitness[i].is_nan() { f64::INFINITY } else { fitness[i] };
        key(a).total_cmp(&key(b)).then(a.cmp(&b))
    });
    order
}

/// The next generation from an evaluated one. Elites come first, in rank order, so
/// their fitness can be carried over instead of evaluated again.
pub fn next_generation(genes: &[Gene], settings: &Settings, generation: usize, population: &[Vec<f64>], fitness: &[f64]) -> Vec<Vec<f64>> {
    let mut r = rng(settings.seed, generation);
    let order = ranking(fitness);
    let mut next: Vec<Vec<f64>> = order.iter().take(settings.elites).map(|&i| population[i].clone()).collect();
    let rank_of = |i: usize| order.iter().position(|&j| j == i).unwrap_or(usize::MAX);
    let pick = |r: &mut Pcg64| -> usize {
        (0..settings.tournament.max(1)).map(|_| r.random_range(0..population.len())).min_by_key(|&i| rank_of(i)).unwrap_or(0)
    };
    while next.len() < settings.population {
        let a = &population[pick(&mut r)];
        let b = &population[pick(&mut r)];
        let mut child: Vec<f64> = if r.random::<f64>() < settings.crossover {
            a.iter()
                .zip(b)
                .map(|(&x, &y)| {
                    let (lo, hi) = (x.min(y), x.max(y));
                    let d = settings.blend_alpha * (hi - lo);
                    lo - d + (hi - lo + 2.0 * d) * r.random::<f64>()
                })
                .collect()
        } else {
            a.clone()
        };
        for (x, g) in child.iter_mut().zip(genes) {
            if r.random::<f64>() < settings.mutation {
                *x += settings.mutation_scale * (g.hi - g.lo) * standard_normal(&mut r);
            }
            *x = x.clamp(g.lo, g.hi);
        }
        next.push(child);
    }
    next
}

/// A standard normal draw (Box–Muller), so no distribution crate is needed for one line.
fn standard_normal(r: &mut Pcg64) -> f64 {
    let u1: f64 = 1.0 - r.random::<f64>();
    let u2: f64 = r.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn genes() -> Vec<Gene> {
        vec![Gene { path: "a".into(), lo: 0.0, hi: 400.0 }, Gene { path: "b".into(), lo: 0.0, hi: 20.0 }]
    }

    /// A bowl with its minimum at (123, 4.5).
    fn bowl(x: &[f64]) -> f64 {
        ((x[0] - 123.0) / 400.0).powi(2) + ((x[1] - 4.5) / 20.0).powi(2)
    }

    fn optimize(settings: &Settings) -> (Vec<f64>, f64) {
        let g = genes();
        let mut pop = initial_population(&g, settings, None);
        let mut fit: Vec<f64> = pop.iter().map(|x| bowl(x)).collect();
        for generation in 0..settings.generations {
            pop = next_generation(&g, settings, generation, &pop, &fit);
            fit = pop.iter().map(|x| bowl(x)).collect();
        }
        let best = ranking(&fit)[0];
        (pop[best].clone(), fit[best])
    }

    #[test]
    fn finds_the_minimum_of_a_bowl() {
        let (x, f) = optimize(&Settings { generations: 40, ..Settings::default() });
        assert!(f < 1e-4, "best {x:?} with {f}");
    }

    #[test]
    fn the_same_seed_gives_the_same_result_and_another_seed_another() {
        let s = Settings { generations: 5, ..Settings::default() };
        assert_eq!(optimize(&s), optimize(&s));
        assert_ne!(optimize(&s).0, optimize(&Settings { seed: 2, ..s }).0);
    }

    #[test]
    fn children_stay_in_bounds_and_elites_survive() {
        let g = genes();
        let s = Settings::default();
        let pop = initial_population(&g, &s, Some(vec![123.0, 4.5]));
        let fit: Vec<f64> = pop.iter().map(|x| bowl(x)).collect();
        let next = next_generation(&g, &s, 0, &pop, &fit);
        assert_eq!(next.len(), 30);
        assert_eq!(next[0], vec![123.0, 4.5], "the best is kept first");
        assert!(next.iter().all(|x| (0.0..=400.0).contains(&x[0]) && (0.0..=20.0).contains(&x[1])));
    }
}
