//! Campaign benchmark: 1000 runs of the 60 s unhealthy launch (6 million closed-loop steps)
//! with random model-error factors and start offsets, on 1 and on 2 threads.

use criterion::{criterion_group, criterion_main, Criterion};
use waverider_analysis::flight::PaperLaw;
use waverider_analysis::montecarlo::{run_campaign, Campaign, CampaignProblem};
use waverider_analysis::scenario::Scenario;
use waverider_design::Gains;
use waverider_model::{TruthVehicle, VehicleParams};

fn thousand_launches(c: &mut Criterion) {
    let p = VehicleParams::default_vehicle();
    let sc = Scenario::load("unhealthy-launch", &p).unwrap();
    let campaign = Campaign::default();
    let truth = TruthVehicle::new(&p, sc.start.mass_kg).unwrap();
    let indices: Vec<usize> = (0..1000).collect();
    let mut g = c.benchmark_group("montecarlo");
    g.sample_size(10);
    for threads in [1, 2] {
        g.bench_function(format!("1000 launches of 60 s, {threads} thread(s)"), |b| {
            b.iter(|| {
                let problem = CampaignProblem {
                    params: &p,
                    plant: &truth,
                    law: &PaperLaw::new(Gains::default()),
                    scenario: &sc,
                    campaign: &campaign,
                    seed: 0,
                };
                run_campaign(&problem, &indices, Some(threads), 0, &|_| {}).unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, thousand_launches);
criterion_main!(benches);
