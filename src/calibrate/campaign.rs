//! A resumable calibration campaign. Each (stage, point, test, seed) is one job
//! whose result is written atomically to `DIR/<stage>/p<NNN>-<test>-s<seed>.json`
//! as soon as it finishes; a re-run skips finished jobs and retries failed ones; a
//! failed or diverged run is recorded with its error and does not stop the campaign.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::plan::Plan;
use super::simulator::{Responses, Simulator};
use crate::doe::anova::{AnovaOptions, FitInput, FitModel, FitReport, anova};
use crate::doe::cli::{PointReport, RegionKind, optimize_models};
use crate::doe::design::{
    CcdAlpha, Coding, box_behnken, central_composite, plackett_burman_matrix,
};
use crate::doe::model::{ModelKind, model_terms};
use crate::doe::replicates::compare_centres;
use crate::error::{Error, Result};
use crate::io::write_atomic;

/// A design point: coded levels of the stage's factors and every factor's natural value.
type Point = (Vec<f64>, Vec<(String, f64)>);

/// Stages of a campaign.
pub const STAGES: [&str; 3] = ["screening", "rsm", "verification"];

/// One job: a parameter point of a stage, one test, one seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Job {
    /// Stage name.
    pub stage: String,
    /// Point index within the stage.
    pub index: usize,
    /// Test name.
    pub test: String,
    /// Seed.
    pub seed: u64,
    /// Coded levels of the stage's factors.
    pub coded: Vec<f64>,
    /// Every factor's natural value, by field path.
    pub params: Vec<(String, f64)>,
}

impl Job {
    /// `stage:index:test:seed`, the id used by `--point` and in file names.
    pub fn id(&self) -> String {
        format!("{}:{}:{}:{}", self.stage, self.index, self.test, self.seed)
    }

    fn file(&self, dir: &Path) -> PathBuf {
        dir.join(&self.stage).join(format!(
            "p{:03}-{}-s{}.json",
            self.index, self.test, self.seed
        ))
    }
}

/// The recorded outcome of a job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobResult {
    /// The job.
    pub job: Job,
    /// `ok` or `failed`.
    pub status: String,
    /// Responses (empty when failed).
    pub responses: Responses,
    /// Error text of a failed run.
    pub error: Option<String>,
    /// Wall time [s].
    pub wall_s: f64,
}

/// Fit summary of one response.
#[derive(Debug, Clone, Serialize)]
pub struct FitSummary {
    /// Response.
    pub response: String,
    /// R².
    pub r2: f64,
    /// Adjusted R².
    pub adj_r2: f64,
    /// Predicted R² (PRESS).
    pub pred_r2: Option<f64>,
    /// P of the model F test.
    pub model_p: Option<f64>,
    /// P of lack of fit against pure error.
    pub lack_of_fit_p: Option<f64>,
    /// Terms and coefficients in coded units.
    pub coefficients: Vec<(String, f64)>,
}

/// One verification comparison.
#[derive(Debug, Clone, Serialize)]
pub struct VerificationRow {
    /// Response.
    pub response: String,
    /// Target value.
    pub target: f64,
    /// Values of the repeats.
    pub values: Vec<f64>,
    /// Mean of the repeats.
    pub mean: f64,
    /// 100·(mean − target)/target.
    pub error_pct: f64,
}

/// What a finished campaign reports.
#[derive(Debug, Clone, Serialize)]
pub struct CampaignSummary {
    /// Plan name.
    pub plan: String,
    /// Simulator name.
    pub simulator: String,
    /// Factors by ascending smallest screening P (name, P).
    pub screening_ranking: Vec<(String, f64)>,
    /// Factors carried to the response surface.
    pub kept: Vec<String>,
    /// Response-surface fits.
    pub fits: Vec<FitSummary>,
    /// Every optimum with D within 1e-6 of the best.
    pub optima: Vec<PointReport>,
    /// Every exact solution of "all responses on target" (two factors, two targets).
    pub exact_solutions: Vec<PointReport>,
    /// The parameters verified (every factor, natural units).
    pub calibrated: Vec<(String, f64)>,
    /// Verification rows.
    pub verification: Vec<VerificationRow>,
    /// Jobs that failed, with their errors.
    pub failed: Vec<(String, String)>,
    /// Warnings for the engineer.
    pub warnings: Vec<String>,
    /// Number of simulations run or reused.
    pub simulations: usize,
}

/// A campaign: a plan, an output directory and a simulator.
pub struct Campaign<'a> {
    /// The plan.
    pub plan: &'a Plan,
    /// Output directory.
    pub dir: PathBuf,
    /// The simulator.
    pub sim: &'a dyn Simulator,
}

fn invalid(e: impl std::fmt::Display) -> Error {
    Error::Invalid(e.to_string())
}

impl Campaign<'_> {
    /// Jobs of a stage. In the design stages every point gets its own seed
    /// (plan seed · 1000 + point index), so that replicated points (centre runs) are
    /// independent simulations whose spread estimates pure error.
    fn jobs_for(&self, stage: &str, points: &[Point], seeds: &[u64]) -> Vec<Job> {
        let mut jobs = Vec::new();
        for (index, (coded, params)) in points.iter().enumerate() {
            for test in self.plan.tests() {
                for &seed in seeds {
                    let seed = if stage == "verification" {
                        seed
                    } else {
                        seed * 1000 + index as u64
                    };
                    jobs.push(Job {
                        stage: stage.into(),
                        index,
                        test: test.clone(),
                        seed,
                        coded: coded.clone(),
                        params: params.clone(),
                    });
                }
            }
        }
        jobs
    }

    /// Screening points: an N-run Plackett–Burman design (its first columns are the
    /// factors, coded ±1 = low/high; the rest are dummy columns), plus centre points.
    pub fn screening_jobs(&self) -> Result<Vec<Job>> {
        let f = &self.plan.factors;
        let n = self.plan.screening.runs;
        if n <= f.len() {
            return Err(Error::Invalid(format!(
                "screening.runs = {n} cannot hold {} factors",
                f.len()
            )));
        }
        let mut runs = plackett_burman_matrix(n).map_err(invalid)?;
        runs.extend(std::iter::repeat_n(
            vec![0.0; n - 1],
            self.plan.screening.centre_points,
        ));
        let points: Vec<_> = runs
            .iter()
            .map(|r| {
                let coded = r[..f.len()].to_vec();
                let params = f
                    .iter()
                    .zip(&coded)
                    .map(|(f, c)| (f.path.clone(), f.centre() + c * 0.5 * (f.high - f.low)))
                    .collect();
                (r.clone(), params)
            })
            .collect();
        Ok(self.jobs_for("screening", &points, &self.plan.plan.seeds))
    }

    /// Response-surface points over the kept factors (coded by their rsm range);
    /// the other factors stay at the centre of their screening range (as the paper).
    pub fn rsm_jobs(&self, kept: &[usize]) -> Result<Vec<Job>> {
        let k = kept.len();
        let c = self.plan.rsm.centre_points;
        let d = if self.plan.rsm.design == "bbd" {
            box_behnken(k, c)
        } else {
            let alpha = match self.plan.rsm.alpha.as_str() {
                "face" => CcdAlpha::Face,
                "inscribed" => CcdAlpha::Inscribed,
                _ => CcdAlpha::Rotatable,
            };
            central_composite(k, c, alpha)
        }
        .map_err(invalid)?;
        let points: Vec<_> = d
            .runs
            .iter()
            .map(|coded| (coded.clone(), self.natural(kept, coded)))
            .collect();
        Ok(self.jobs_for("rsm", &points, &self.plan.plan.seeds))
    }

    /// Every factor's natural value for coded levels of the kept factors.
    fn natural(&self, kept: &[usize], coded: &[f64]) -> Vec<(String, f64)> {
        self.plan
            .factors
            .iter()
            .enumerate()
            .map(|(i, f)| match kept.iter().position(|&k| k == i) {
                Some(j) => {
                    let (c, s) = f.rsm_coding();
                    (f.path.clone(), c + s * coded[j])
                }
                None => (f.path.clone(), f.centre()),
            })
            .collect()
    }

    fn read_result(&self, job: &Job) -> Option<JobResult> {
        let text = std::fs::read_to_string(job.file(&self.dir)).ok()?;
        serde_json::from_str::<JobResult>(&text)
            .ok()
            .filter(|r| r.job == *job)
    }

    /// Runs one job now and records it (atomically).
    pub fn run_job(&self, job: &Job) -> Result<JobResult> {
        let t0 = Instant::now();
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            self.sim.run(&job.test, &job.params, job.seed)
        }))
        .unwrap_or_else(|p| {
            Err(format!(
                "simulator panicked: {}",
                p.downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default()
            ))
        });
        let outcome = outcome.and_then(|r| match r.iter().find(|(_, v)| !v.is_finite()) {
            Some((k, v)) => Err(format!("response {k} is {v} (diverged run)")),
            None => Ok(r),
        });
        let (status, responses, error) = match outcome {
            Ok(r) => ("ok", r, None),
            Err(e) => ("failed", Responses::new(), Some(e)),
        };
        let r = JobResult {
            job: job.clone(),
            status: status.into(),
            responses,
            error,
            wall_s: t0.elapsed().as_secs_f64(),
        };
        let text = serde_json::to_string_pretty(&r).map_err(invalid)?;
        write_atomic(&job.file(&self.dir), text.as_bytes())?;
        Ok(r)
    }

    /// Runs the jobs not yet finished (in parallel on the rayon pool) and returns
    /// every job's result in job order.
    pub fn run_jobs(&self, jobs: &[Job]) -> Result<Vec<JobResult>> {
        let done: Vec<Option<JobResult>> = jobs
            .iter()
            .map(|j| self.read_result(j).filter(|r| r.status == "ok"))
            .collect();
        let pending: Vec<&Job> = jobs
            .iter()
            .zip(&done)
            .filter(|(_, d)| d.is_none())
            .map(|(j, _)| j)
            .collect();
        let fresh: Vec<Result<JobResult>> = pending.par_iter().map(|j| self.run_job(j)).collect();
        let mut fresh = fresh.into_iter().collect::<Result<Vec<_>>>()?.into_iter();
        Ok(done
            .into_iter()
            .map(|d| d.unwrap_or_else(|| fresh.next().expect("one result per pending job")))
            .collect())
    }

    /// Mean response per point (over the ok seeds); `None` where all seeds failed.
    fn point_means(results: &[JobResult], n_points: usize, response: &str) -> Vec<Option<f64>> {
        (0..n_points)
            .map(|i| {
                let v: Vec<f64> = results
                    .iter()
                    .filter(|r| r.job.index == i && r.status == "ok")
                    .filter_map(|r| r.responses.get(response).copied())
                    .collect();
                (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
            })
            .collect()
    }

    fn fit_input(
        stage: &str,
        names: &[String],
        runs: &[Vec<f64>],
        means: &[Option<f64>],
        response: &str,
    ) -> FitInput {
        let (runs, y): (Vec<_>, Vec<_>) = runs
            .iter()
            .zip(means)
            .filter_map(|(r, m)| m.map(|m| (r[..names.len()].to_vec(), m)))
            .unzip();
        FitInput {
            context: format!("{stage} stage"),
            var_names: names.to_vec(),
            n_factors: names.len(),
            runs,
            response: response.into(),
            y,
        }
    }

    /// Fits one response of a stage with a polynomial model.
    fn fit_response(
        stage: &str,
        names: &[String],
        jobs: &[Job],
        results: &[JobResult],
        response: &str,
        kind: ModelKind,
    ) -> Result<(FitInput, FitReport)> {
        let runs = distinct_points(jobs);
        let input = Self::fit_input(
            stage,
            names,
            &runs,
            &Self::point_means(results, runs.len(), response),
            response,
        );
        let rep = anova(
            &input,
            &model_terms(names.len(), 0, kind),
            AnovaOptions::default(),
        )
        .map_err(invalid)?;
        Ok((input, rep))
    }

    /// Ranks factors by their smallest main-effect P over the responses.
    fn screen(&self, results: &[JobResult], jobs: &[Job]) -> Result<Vec<(usize, f64)>> {
        let names: Vec<String> = self.plan.factors.iter().map(|f| f.name.clone()).collect();
        let mut best = vec![f64::INFINITY; names.len()];
        for t in &self.plan.targets {
            let (_, rep) = Self::fit_response(
                "screening",
                &names,
                jobs,
                results,
                &t.response,
                ModelKind::Linear,
            )?;
            for (i, n) in names.iter().enumerate() {
                if let Some(p) = rep
                    .term_rows
                    .iter()
                    .find(|r| &r.source == n)
                    .and_then(|r| r.p)
                {
                    best[i] = best[i].min(p);
                }
            }
        }
        let mut order: Vec<(usize, f64)> = best.into_iter().enumerate().collect();
        order.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        Ok(order)
    }

    fn fit_rsm(
        &self,
        results: &[JobResult],
        jobs: &[Job],
        kept: &[usize],
    ) -> Result<Vec<(FitModel, FitReport)>> {
        let names: Vec<String> = kept
            .iter()
            .map(|&i| self.plan.factors[i].name.clone())
            .collect();
        let coding: Vec<Option<Coding>> = kept
            .iter()
            .map(|&i| {
                let (c, s) = self.plan.factors[i].rsm_coding();
                Coding::new(c, s).ok()
            })
            .collect();
        self.plan
            .targets
            .iter()
            .map(|t| {
                let (input, rep) = Self::fit_response(
                    "rsm",
                    &names,
                    jobs,
                    results,
                    &t.response,
                    ModelKind::Quadratic,
                )?;
                Ok((FitModel::from_report(&rep, &input, coding.clone()), rep))
            })
            .collect()
    }

    /// Runs (or resumes) the whole campaign and writes `summary.json` and `report.md`.
    pub fn run(&self) -> Result<CampaignSummary> {
        let mut warnings = Vec::new();
        let s_jobs = self.screening_jobs()?;
        let s_res = self.run_jobs(&s_jobs)?;
        let ranking = self.screen(&s_res, &s_jobs)?;
        let kept: Vec<usize> = ranking
            .iter()
            .take(self.plan.screening.keep)
            .map(|r| r.0)
            .collect();
        let r_jobs = self.rsm_jobs(&kept)?;
        let r_res = self.run_jobs(&r_jobs)?;
        let fits = self.fit_rsm(&r_res, &r_jobs, &kept)?;
        for (_, rep) in &fits {
            if let Some(p) = rep
                .lack_of_fit
                .as_ref()
                .and_then(|l| l.p)
                .filter(|p| *p < 0.05)
            {
                warnings.push(format!(
                    "{}: significant lack of fit (P = {p:.4}) against the centre replicates",
                    rep.response
                ));
            }
        }
        warnings.extend(self.centre_consistency(&s_res, &s_jobs, &r_res, &r_jobs, &kept));
        let targets: Vec<(String, f64)> = self
            .plan
            .targets
            .iter()
            .map(|t| (t.response.clone(), t.value))
            .collect();
        let importance: Vec<u8> = self.plan.targets.iter().map(|t| t.importance).collect();
        let mut models: Vec<FitModel> = fits.iter().map(|f| f.0.clone()).collect();
        for (m, t) in models.iter_mut().zip(&self.plan.targets) {
            // Derringer–Suich target-is-best needs L < T < U; by default L and U are the
            // observed extremes. A target outside them is an extrapolation: widen the
            // limits to include it (as a Design-Expert user would) and say so.
            if !(m.y_min < t.value && t.value < m.y_max) {
                let pad = 0.1 * (m.y_max - m.y_min).abs().max(t.value.abs() * 1e-3);
                warnings.push(format!("{}: target {} lies outside the observed range [{:.4}, {:.4}] of the design; desirability limits widened (extrapolation)", t.response, t.value, m.y_min, m.y_max));
                m.y_min = m.y_min.min(t.value - pad);
                m.y_max = m.y_max.max(t.value + pad);
            }
        }
        let opt = optimize_models(models, &targets, &importance, RegionKind::Circle, 0.95)
            .map_err(invalid)?;
        let chosen = opt
            .optima
            .first()
            .ok_or_else(|| Error::Invalid("the desirability search found no optimum".into()))?;
        if opt.optima.len() > 1 {
            warnings.push(format!("{} distinct optima with the same desirability: the calibration is not unique (verified: the first)", opt.optima.len()));
        }
        let outside = opt.exact.iter().filter(|p| !p.inside_circle).count();
        if outside > 0 {
            warnings.push(format!("{} exact solution(s) of the targets lie outside the rotatable circle (extrapolation)", outside));
        }
        let calibrated = self.natural(&kept, &chosen.coded);
        let seeds: Vec<u64> = (1..=self.plan.verification.repeats as u64)
            .map(|i| 1000 + i)
            .collect();
        let v_jobs = self.jobs_for(
            "verification",
            &[(chosen.coded.clone(), calibrated.clone())],
            &seeds,
        );
        let v_res = self.run_jobs(&v_jobs)?;
        let verification = self.verification_rows(&v_res);
        let all: Vec<&JobResult> = s_res.iter().chain(&r_res).chain(&v_res).collect();
        let summary = CampaignSummary {
            plan: self.plan.plan.name.clone(),
            simulator: self.sim.name(),
            screening_ranking: ranking
                .iter()
                .map(|(i, p)| (self.plan.factors[*i].name.clone(), *p))
                .collect(),
            kept: kept
                .iter()
                .map(|&i| self.plan.factors[i].name.clone())
                .collect(),
            fits: fits.iter().map(|(_, r)| fit_summary(r)).collect(),
            optima: opt.optima.clone(),
            exact_solutions: opt.exact.clone(),
            calibrated,
            verification,
            failed: all
                .iter()
                .filter(|r| r.status != "ok")
                .map(|r| (r.job.id(), r.error.clone().unwrap_or_default()))
                .collect(),
            warnings,
            simulations: all.len(),
        };
        let json = serde_json::to_string_pretty(&summary).map_err(invalid)?;
        write_atomic(&self.dir.join("summary.json"), json.as_bytes())?;
        write_atomic(&self.dir.join("report.md"), report_md(&summary).as_bytes())?;
        Ok(summary)
    }

    fn verification_rows(&self, res: &[JobResult]) -> Vec<VerificationRow> {
        self.plan
            .targets
            .iter()
            .map(|t| {
                let values: Vec<f64> = res
                    .iter()
                    .filter(|r| r.status == "ok")
                    .filter_map(|r| r.responses.get(&t.response).copied())
                    .collect();
                let mean = values.iter().sum::<f64>() / values.len().max(1) as f64;
                VerificationRow {
                    response: t.response.clone(),
                    target: t.value,
                    mean,
                    error_pct: 100.0 * (mean - t.value) / t.value,
                    values,
                }
            })
            .collect()
    }

    /// Flags a parameter point replicated in both designs whose responses disagree
    /// beyond their noise (the paper's PB and CCD centres differ by ≈ 18° and 19 points;
    /// two-sample t test against the pooled pure error, `doe::replicates`).
    fn centre_consistency(
        &self,
        s_res: &[JobResult],
        s_jobs: &[Job],
        r_res: &[JobResult],
        r_jobs: &[Job],
        kept: &[usize],
    ) -> Vec<String> {
        let same_point = kept.iter().all(|&i| {
            let f = &self.plan.factors[i];
            (f.rsm_coding().0 - f.centre()).abs() <= 1e-12 * f.centre().abs().max(1.0)
        });
        if !same_point {
            return vec![];
        }
        let centre = |res: &[JobResult], jobs: &[Job], resp: &str| -> Vec<f64> {
            res.iter()
                .zip(jobs)
                .filter(|(r, j)| r.status == "ok" && j.coded.iter().all(|c| *c == 0.0))
                .filter_map(|(r, _)| r.responses.get(resp).copied())
                .collect()
        };
        let mut out = Vec::new();
        for t in &self.plan.targets {
            let (a, b) = (
                centre(s_res, s_jobs, &t.response),
                centre(r_res, r_jobs, &t.response),
            );
            if let Ok(c) = compare_centres(a, b, &t.response, 0.05)
                && c.disagree
            {
                out.push(format!("{}: the screening and response-surface centres are the same parameter point but differ by {:+.4} (t = {:.2}, P = {:.2e} against their pure error)", t.response, c.difference, c.t, c.p));
            }
        }
        out
    }

    /// Writes a job-array script and a command list for the next unfinished stage
    /// (`--emit slurm`); returns the script path, or `None` when the campaign is complete.
    pub fn emit_slurm(&self, plan_path: &Path) -> Result<Option<PathBuf>> {
        let s_jobs = self.screening_jobs()?;
        let mut pending: Vec<Job> = s_jobs
            .iter()
            .filter(|j| self.read_result(j).is_none_or(|r| r.status != "ok"))
            .cloned()
            .collect();
        if pending.is_empty() {
            let s_res = self.run_jobs(&s_jobs)?;
            let kept: Vec<usize> = self
                .screen(&s_res, &s_jobs)?
                .iter()
                .take(self.plan.screening.keep)
                .map(|r| r.0)
                .collect();
            pending = self
                .rsm_jobs(&kept)?
                .into_iter()
                .filter(|j| self.read_result(j).is_none_or(|r| r.status != "ok"))
                .collect();
        }
        let Some(stage) = pending.first().map(|j| j.stage.clone()) else {
            return Ok(None);
        };
        let exe = std::env::current_exe()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|_| "xcheck".into());
        let commands: String = pending
            .iter()
            .map(|j| {
                format!(
                    "{exe} calibrate {} --out {} --point {}\n",
                    plan_path.display(),
                    self.dir.display(),
                    j.id()
                )
            })
            .collect();
        let list = self.dir.join("slurm").join(format!("{stage}.commands"));
        write_atomic(&list, commands.as_bytes())?;
        let script = format!(
            "#!/bin/bash\n#SBATCH --job-name={}-{stage}\n#SBATCH --array=0-{}\n#SBATCH --cpus-per-task=2\n# One design point per array task; re-run `xcheck calibrate --emit slurm` afterwards for the next stage.\nsed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" {} | bash\n",
            self.plan.plan.name,
            pending.len() - 1,
            list.display()
        );
        let path = self.dir.join("slurm").join(format!("{stage}.sbatch"));
        write_atomic(&path, script.as_bytes())?;
        Ok(Some(path))
    }

    /// Finds the job of an id `stage:index:test:seed` (for `--point`).
    pub fn job_by_id(&self, id: &str) -> Result<Job> {
        let stage = id.split(':').next().unwrap_or("");
        let jobs = match stage {
            "screening" => self.screening_jobs()?,
            "rsm" => {
                let s_jobs = self.screening_jobs()?;
                let s_res: Vec<JobResult> =
                    s_jobs.iter().filter_map(|j| self.read_result(j)).collect();
                if s_res.len() < s_jobs.len() {
                    return Err(Error::Invalid(format!(
                        "{id}: the screening stage is not finished"
                    )));
                }
                let kept: Vec<usize> = self
                    .screen(&s_res, &s_jobs)?
                    .iter()
                    .take(self.plan.screening.keep)
                    .map(|r| r.0)
                    .collect();
                self.rsm_jobs(&kept)?
            }
            _ => {
                return Err(Error::Invalid(format!(
                    "{id}: unknown stage (screening | rsm)"
                )));
            }
        };
        jobs.into_iter()
            .find(|j| j.id() == id)
            .ok_or_else(|| Error::Invalid(format!("no job {id}")))
    }
}

/// Coded points in job order (one per index).
fn distinct_points(jobs: &[Job]) -> Vec<Vec<f64>> {
    let mut by_index: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
    for j in jobs {
        by_index.entry(j.index).or_insert_with(|| j.coded.clone());
    }
    by_index.into_values().collect()
}

fn fit_summary(r: &FitReport) -> FitSummary {
    FitSummary {
        response: r.response.clone(),
        r2: r.r2,
        adj_r2: r.adj_r2,
        pred_r2: r.pred_r2,
        model_p: r.model.p,
        lack_of_fit_p: r.lack_of_fit.as_ref().and_then(|l| l.p),
        coefficients: r
            .terms
            .iter()
            .zip(&r.coefficients)
            .map(|(t, c)| (t.name(&r.var_names), *c))
            .collect(),
    }
}

fn report_md(s: &CampaignSummary) -> String {
    let mut m = format!(
        "# Calibration campaign `{}`\n\nSimulator: {}. Simulations: {}.\n\n## Screening\n\n| factor | smallest P |\n|---|---|\n",
        s.plan, s.simulator, s.simulations
    );
    for (f, p) in &s.screening_ranking {
        m.push_str(&format!("| {f} | {p:.4} |\n"));
    }
    m.push_str(&format!("\nKept: {}.\n\n## Response surfaces\n\n| response | R² | adj. R² | pred. R² | model P | lack-of-fit P |\n|---|---|---|---|---|---|\n", s.kept.join(", ")));
    let o = |v: Option<f64>| v.map(|v| format!("{v:.4}")).unwrap_or_else(|| "–".into());
    for f in &s.fits {
        m.push_str(&format!(
            "| {} | {:.4} | {:.4} | {} | {} | {} |\n",
            f.response,
            f.r2,
            f.adj_r2,
            o(f.pred_r2),
            o(f.model_p),
            o(f.lack_of_fit_p)
        ));
    }
    m.push_str("\n## Optima and exact solutions (coded → natural)\n\n");
    for (label, pts) in [("optimum", &s.optima), ("exact", &s.exact_solutions)] {
        for p in pts {
            let nat: Vec<String> = p
                .natural
                .iter()
                .map(|v| v.map(|v| format!("{v:.4}")).unwrap_or_default())
                .collect();
            m.push_str(&format!(
                "- {label}: coded {:?}, natural [{}], D = {:.6}, inside circle: {}\n",
                p.coded
                    .iter()
                    .map(|c| (c * 1e4).round() / 1e4)
                    .collect::<Vec<_>>(),
                nat.join(", "),
                p.d,
                p.inside_circle
            ));
        }
    }
    m.push_str("\n## Verification at the calibrated parameters\n\n| response | target | mean of repeats | error % |\n|---|---|---|---|\n");
    for v in &s.verification {
        m.push_str(&format!(
            "| {} | {} | {:.4} | {:+.2} |\n",
            v.response, v.target, v.mean, v.error_pct
        ));
    }
    if !s.warnings.is_empty() {
        m.push_str("\n## Warnings\n\n");
        for w in &s.warnings {
            m.push_str(&format!("- {w}\n"));
        }
    }
    if !s.failed.is_empty() {
        m.push_str("\n## Failed runs\n\n");
        for (id, e) in &s.failed {
            m.push_str(&format!("- `{id}`: {e}\n"));
        }
    }
    m
}
