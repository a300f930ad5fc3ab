//! The evolutionary algorithm of Fig. 7 as an explicit state ([`Ga`]) stepped by
//! [`Ga::next_iter`], and the one-call [`learn`].

use super::fitness::{self, Evaluation, PatternTable};
use super::{Confidence, ExampleValues, InitialPopulation, LearnerError, ValidGaParams};
use crate::chromosome::{Chromosome, GeneRanges};
use crate::dataset::LabeledPattern;
use crate::qftp::Persistence;
use crate::rule::Rule;
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, HashSet};
use std::sync::Arc;

/// One rule of the population with its evaluation and its share of the tokens.
#[derive(Clone, Debug)]
pub struct Individual {
    /// The genes (Fig. 6).
    pub chromosome: Chromosome,
    /// The decoded rule.
    pub rule: Rule,
    /// Sum of the rule's DOF over the training examples.
    pub tp: f64,
    /// Sum of the rule's DOF over the static training patterns.
    pub fp: f64,
    /// Eq. (13): `support * confidence`.
    pub fitness_raw: f64,
    /// Examples whose token the rule seized (`seized_ex`).
    pub seized: usize,
    /// Eq. (14): `fitness_raw * seized_ex / covered_ex`.
    pub fitness: f64,
    /// Covered examples (token indices): shared between copies.
    covered: Arc<Vec<u32>>,
}

impl Individual {
    /// Examples covered by the rule (DOF > 0): `covered_ex`.
    pub fn covered(&self) -> usize {
        self.covered.len()
    }

    /// The final selection's test: at least one seized example and `seized_ex >= fp`.
    pub fn is_selected(&self) -> bool {
        self.seized >= 1 && self.seized as f64 >= self.fp
    }
}

/// What an iteration left: for progress bars, logs and tests.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IterStats {
    /// Iterations done (0 right after [`Ga::init`]).
    pub iteration: usize,
    /// Individuals in the population after the resize.
    pub population: usize,
    /// Largest Eq. (14) fitness in the population (0 if it is empty).
    pub best_fitness: f64,
    /// Mean Eq. (14) fitness of the population (0 if it is empty).
    pub mean_fitness: f64,
    /// Training examples covered (DOF > 0) by at least one individual, i.e. whose token is
    /// seized.
    pub covered: usize,
    /// Training examples (tokens).
    pub n_ex: usize,
    /// Rules the final selection would keep now.
    pub selected: usize,
    /// Rules evaluated on the training data during this step (chromosomes not seen before).
    pub evaluations: usize,
    /// Size of the examples population (rules of single examples with non-null fitness).
    pub examples_population: usize,
}

/// The state of the evolutionary algorithm (Fig. 7): the examples population, the current
/// population with its tokens, and the random stream.
///
/// [`Ga::init`] does step 1 (generate one rule per example, evaluate, resize (i));
/// each [`Ga::next_iter`] does step 2 once (crossover and mutation, evaluation, token
/// competition, resize (ii) with refill); [`Ga::finish`] does step 3 (rule selection).
pub struct Ga<'a> {
    data: &'a [&'a LabeledPattern],
    params: ValidGaParams,
    ranges: GeneRanges,
    table: PatternTable,
    examples: Vec<Individual>,
    population: Vec<Individual>,
    rng: ChaCha8Rng,
    iteration: usize,
    last_evaluations: usize,
    cache: HashMap<Key, Individual>,
}

impl<'a> Ga<'a> {
    /// Step 1 of Fig. 7: one chromosome per moving example (`Chromosome::from_example` with
    /// the example's `(n_neighbors, t_b)` chosen per [`ExampleValues`]), evaluated on all of
    /// `data`; the individuals with null fitness are dropped (the *examples population*) and
    /// `pop_size` of it form the initial population: the fittest (ties: data order) or the
    /// first, per [`InitialPopulation`].
    ///
    /// Gene ranges come from all patterns of `data` ([`GeneRanges::from_patterns`]).
    /// All random choices come from one ChaCha8 stream seeded with `seed` and drawn in a fixed
    /// sequential order (example values, pairing, crossover, mutation); the parallel work
    /// (evaluation) draws nothing, so no per-task stream is needed.
    pub fn init(
        data: &'a [&'a LabeledPattern],
        params: &ValidGaParams,
        seed: u64,
    ) -> Result<Self, LearnerError> {
        let table = PatternTable::new(data)?;
        if table.n_ex() == 0 {
            return Err(LearnerError::NoExamples {
                patterns: data.len(),
            });
        }
        let mut ranges = GeneRanges::from_patterns(
            data.iter().map(|p| &p.pattern),
            table.t_before(),
            table.n_max(),
        );
        ranges.evolve_persistence = params.evolve_persistence;
        if params.width {
            ranges = ranges.with_width(data.iter().map(|p| &p.pattern));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let chromosomes: Vec<Chromosome> = data
            .iter()
            .filter(|p| p.moving)
            .map(|lp| {
                let p = &lp.pattern;
                let summary = match params.example_values {
                    ExampleValues::Random => {
                        let n = rng.random_range(0..=table.n_max());
                        let t_b = rng.random_range(1..=p.instants.max(1));
                        p.summary(n, t_b)
                    }
                    ExampleValues::BestAveragePnew => p.best_summary(),
                };
                Chromosome::from_example(&summary, &ranges).with_width(p.width(), &ranges)
            })
            .collect();
        let mut ga = Ga {
            data,
            params: params.clone(),
            ranges,
            table,
            examples: Vec::new(),
            population: Vec::new(),
            rng,
            iteration: 0,
            last_evaluations: 0,
            cache: HashMap::new(),
        };
        let mut examples = ga.evaluate_all(chromosomes);
        ga.compete(&mut examples);
        examples.retain(|i| i.fitness > 0.0);
        let mut population = examples.clone();
        if ga.params.initial_population == InitialPopulation::Fittest {
            sort_by_fitness(&mut population);
        }
        population.truncate(ga.params.pop_size);
        ga.compete(&mut population);
        ga.examples = examples;
        ga.population = population;
        Ok(ga)
    }

    /// Step 2 of Fig. 7, once: every individual is paired once (a random permutation, pairs
    /// drawn without replacement; with an odd count the last one is paired with nobody and
    /// only mutated), each pair is crossed with probability `p_c` (two-point crossover),
    /// each offspring mutated with probability `p_m` (random mutation with probability
    /// `p_rm`, else step), and added; the doubled population is evaluated (in parallel: new
    /// chromosomes only), tokens are competed for, individuals with null fitness removed and
    /// the `pop_size` fittest kept. If fewer remain, rules of the examples population that
    /// cover examples nobody covers are added, then mutated copies of the best individuals.
    pub fn next_iter(&mut self) -> IterStats {
        let n = self.population.len();
        let mut order: Vec<usize> = (0..n).collect();
        order.shuffle(&mut self.rng);
        let (p_c, p_m, p_rm) = (self.params.p_c, self.params.p_m, self.params.p_rm);
        let mut offspring: Vec<Chromosome> = Vec::with_capacity(n);
        for pair in order.chunks(2) {
            let (i, j) = (pair[0], *pair.get(1).unwrap_or(&pair[0]));
            let (mut c1, mut c2) = if pair.len() == 2 && self.rng.random_bool(p_c) {
                self.population[i]
                    .chromosome
                    .two_point_crossover(&self.population[j].chromosome, &mut self.rng)
            } else {
                (
                    self.population[i].chromosome.clone(),
                    self.population[j].chromosome.clone(),
                )
            };
            for c in [&mut c1, &mut c2].into_iter().take(pair.len()) {
                if self.rng.random_bool(p_m) {
                    c.mutate(p_rm, &self.ranges, &mut self.rng);
                }
            }
            offspring.push(c1);
            if pair.len() == 2 {
                offspring.push(c2);
            }
        }
        self.last_evaluations = 0;
        let children = self.evaluate_all(offspring);
        let mut population = std::mem::take(&mut self.population);
        population.extend(children);
        self.compete(&mut population);
        population.retain(|i| i.fitness > 0.0);
        sort_by_fitness(&mut population);
        population.truncate(self.params.pop_size);
        self.refill(&mut population);
        self.compete(&mut population);
        self.population = population;
        self.iteration += 1;
        self.stats()
    }

    /// Whether `max_iterations` iterations have been done.
    pub fn is_done(&self) -> bool {
        self.iteration >= self.params.max_iterations
    }

    /// Step 3 of Fig. 7: the rules that seized at least one example and whose
    /// `seized_ex >= fp`, fittest first, with the parameters' threshold (a
    /// [`KnowledgeBase`](crate::method::KnowledgeBase) is made from them).
    pub fn finish(self) -> Learned {
        self.learned()
    }

    /// What [`Ga::finish`] would return now.
    pub fn learned(&self) -> Learned {
        Learned {
            rules: self
                .selected()
                .into_iter()
                .map(|i| i.rule.clone())
                .collect(),
            threshold: self.params.threshold,
        }
    }

    /// The individuals the final selection keeps now (their rules are
    /// [`Ga::learned`]'s, in the same order), with their tp, fp and tokens.
    pub fn selected(&self) -> Vec<&Individual> {
        self.population.iter().filter(|i| i.is_selected()).collect()
    }

    /// The statistics of the current state.
    pub fn stats(&self) -> IterStats {
        let pop = &self.population;
        let best_fitness = pop.iter().map(|i| i.fitness).fold(0.0, f64::max);
        let mean_fitness = if pop.is_empty() {
            0.0
        } else {
            pop.iter().map(|i| i.fitness).sum::<f64>() / pop.len() as f64
        };
        IterStats {
            iteration: self.iteration,
            population: pop.len(),
            best_fitness,
            mean_fitness,
            covered: pop.iter().map(|i| i.seized).sum(),
            n_ex: self.table.n_ex(),
            selected: pop.iter().filter(|i| i.is_selected()).count(),
            evaluations: self.last_evaluations,
            examples_population: self.examples.len(),
        }
    }

    /// Iterations done.
    pub fn iteration(&self) -> usize {
        self.iteration
    }

    /// The current population, fittest first.
    pub fn population(&self) -> &[Individual] {
        &self.population
    }

    /// The examples population (one rule per example with non-null initial fitness, in data
    /// order).
    pub fn examples_population(&self) -> &[Individual] {
        &self.examples
    }

    /// The gene ranges taken from the data.
    pub fn ranges(&self) -> &GeneRanges {
        &self.ranges
    }

    /// The training data.
    pub fn data(&self) -> &'a [&'a LabeledPattern] {
        self.data
    }

    /// Decodes and evaluates chromosomes (order kept). Chromosomes seen before are taken from
    /// the cache; the others are evaluated in parallel, each as a sequential sum, so the
    /// results do not depend on the thread count (nor on the cache).
    fn evaluate_all(&mut self, chromosomes: Vec<Chromosome>) -> Vec<Individual> {
        if self.cache.len() > CACHE_LIMIT {
            self.cache.clear();
        }
        let keys: Vec<Key> = chromosomes.iter().map(Key::of).collect();
        let mut missing: Vec<usize> = Vec::new();
        let mut batch = HashSet::new();
        for (i, k) in keys.iter().enumerate() {
            if !self.cache.contains_key(k) && batch.insert(*k) {
                missing.push(i);
            }
        }
        let ctx = Evaluator {
            table: &self.table,
            ranges: &self.ranges,
            confidence: self.params.confidence,
            k: self.params.confidence_factor,
        };
        let fresh: Vec<Individual> = missing
            .par_iter()
            .map(|&i| ctx.evaluate(chromosomes[i].clone()))
            .collect();
        self.last_evaluations += fresh.len();
        for (&i, ind) in missing.iter().zip(fresh) {
            self.cache.insert(keys[i], ind);
        }
        keys.into_iter()
            .zip(chromosomes)
            .map(|(key, c)| {
                self.cache
                    .entry(key)
                    .or_insert_with(|| ctx.evaluate(c))
                    .clone()
            })
            .collect()
    }

    /// Token competition over `pop` and Eq. (14).
    fn compete(&self, pop: &mut [Individual]) {
        let covered: Vec<&[u32]> = pop.iter().map(|i| i.covered.as_slice()).collect();
        let raw: Vec<f64> = pop.iter().map(|i| i.fitness_raw).collect();
        let seized = fitness::token_competition(&covered, &raw, self.table.n_ex());
        for (i, s) in pop.iter_mut().zip(seized) {
            i.seized = s;
            i.fitness = fitness::fitness(i.fitness_raw, s, i.covered.len());
        }
    }

    /// Resize (ii)'s refill up to `pop_size`: first rules of the examples population that
    /// cover an example no individual covers yet (each added rule's examples then count as
    /// covered), then mutated copies (one `mutate` each) of the survivors of the resize, best
    /// first and cycling (of the added example rules if nothing survived).
    fn refill(&mut self, population: &mut Vec<Individual>) {
        let pop_size = self.params.pop_size;
        if population.len() >= pop_size {
            return;
        }
        // The survivors of the resize, fittest first: the "best individuals" to copy.
        let survivors = population.len();
        let mut covered = vec![false; self.table.n_ex()];
        for i in population.iter() {
            for &e in i.covered.iter() {
                covered[e as usize] = true;
            }
        }
        for ex in &self.examples {
            if population.len() >= pop_size {
                return;
            }
            if ex.covered.iter().any(|&e| !covered[e as usize]) {
                for &e in ex.covered.iter() {
                    covered[e as usize] = true;
                }
                population.push(ex.clone());
            }
        }
        let kept = population.len();
        let best = if survivors > 0 { survivors } else { kept };
        if best == 0 {
            return;
        }
        let copies: Vec<Chromosome> = (0..pop_size - kept)
            .map(|k| {
                let mut c = population[k % best].chromosome.clone();
                c.mutate(self.params.p_rm, &self.ranges, &mut self.rng);
                c
            })
            .collect();
        population.extend(self.evaluate_all(copies));
    }
}

/// Evaluated individuals kept by chromosome; cleared when it grows past this.
const CACHE_LIMIT: usize = 20_000;

/// A chromosome's genes as exact bits: the evaluation cache's key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct Key([u64; 11]);

impl Key {
    fn of(c: &Chromosome) -> Self {
        let f = |x: f32| u64::from(x.to_bits());
        let persistence = match c.persistence {
            Persistence::NonPersistence => 0,
            Persistence::Persistence => 1,
            Persistence::PartialPersistence => 2,
        };
        Key([
            f(c.b_gap),
            c.n_neighbors as u64,
            f(c.b_new),
            f(c.b_qs),
            f(c.s_t[0]),
            f(c.s_t[1]),
            f(c.s_t[2]),
            f(c.s_t[3]),
            f(c.b_qt),
            u64::from(c.b_beams),
            persistence,
        ])
    }
}

/// What evaluating a chromosome needs (borrowed from the [`Ga`]).
struct Evaluator<'t> {
    table: &'t PatternTable,
    ranges: &'t GeneRanges,
    confidence: Confidence,
    k: f64,
}

impl Evaluator<'_> {
    /// Decodes `chromosome` and computes tp, fp, the covered examples and Eq. (11)-(13).
    fn evaluate(&self, chromosome: Chromosome) -> Individual {
        let rule = chromosome.decode(self.ranges);
        let Evaluation { tp, fp, covered } = self.table.evaluate(&rule);
        let fitness_raw =
            fitness::support(tp, self.table.n_ex()) * self.confidence.value(tp, fp, self.k);
        Individual {
            chromosome,
            rule,
            tp,
            fp,
            fitness_raw,
            seized: 0,
            fitness: 0.0,
            covered: Arc::new(covered),
        }
    }
}

/// Fittest first; the sort is stable, so ties keep their order.
fn sort_by_fitness(pop: &mut [Individual]) {
    pop.sort_by(|a, b| b.fitness.total_cmp(&a.fitness));
}

/// The rules the GA learned and the classification threshold they go with.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Learned {
    /// The selected rules, fittest first.
    pub rules: Vec<Rule>,
    /// A pattern is positive when the best DOF is at least this.
    pub threshold: f32,
}

impl Learned {
    /// Whether the rules classify `p` positive: its best DOF is above 0 and at least the
    /// threshold (as a knowledge base of these rules does).
    pub fn is_positive(&self, p: &crate::pattern::Pattern) -> bool {
        let best = self.rules.iter().map(|r| r.dof(p)).fold(0.0f32, f32::max);
        best > 0.0 && best >= self.threshold
    }
}

/// Runs Fig. 7 to the end: [`Ga::init`], then [`Ga::next_iter`] until done (calling
/// `observer` after each iteration), then [`Ga::finish`].
pub fn learn(
    data: &[&LabeledPattern],
    params: &ValidGaParams,
    seed: u64,
    observer: &mut dyn FnMut(&IterStats),
) -> Result<Learned, LearnerError> {
    let mut ga = Ga::init(data, params, seed)?;
    while !ga.is_done() {
        let stats = ga.next_iter();
        observer(&stats);
    }
    Ok(ga.finish())
}

#[cfg(test)]
#[path = "ga_tests.rs"]
mod tests;
