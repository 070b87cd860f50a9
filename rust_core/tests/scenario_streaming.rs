//! A streamed scenario run hands on exactly the samples a held run returns, in chunks no longer than
//! asked, and is told what it will get before the first step.

use deepsea_core::io::scenario::prepare_file;
use deepsea_core::run::scenario::{SampleSink, StreamPlan};
use deepsea_core::test_support::configs_dir;
use deepsea_core::{Error, Result};

#[derive(Default)]
struct Collected {
    plan: Option<(Vec<&'static str>, usize, usize)>,
    chunk_rows: Vec<usize>,
    data: Vec<f64>,
    shape: Vec<f64>,
    refuse_at_begin: bool,
}

impl SampleSink for Collected {
    fn begin(&mut self, plan: &StreamPlan) -> Result<()> {
        assert!(self.plan.is_none(), "begin is told once");
        self.plan = Some((plan.columns.to_vec(), plan.samples, plan.shape_points));
        if self.refuse_at_begin {
            return Err(Error::Simulation("no room".into()));
        }
        Ok(())
    }

    fn chunk(&mut self, rows: usize, data: &[f64], shape_m: &[f64]) -> Result<()> {
        assert!(self.plan.is_some(), "begin comes before the first chunk");
        self.chunk_rows.push(rows);
        self.data.extend_from_slice(data);
        self.shape.extend_from_slice(shape_m);
        Ok(())
    }
}

fn streamed_equals_held(file: &str, chunk_rows: usize) {
    let prepared = prepare_file(&configs_dir().join("scenarios").join(file), None).unwrap();
    let held = prepared.run(false).unwrap();
    let mut sink = Collected::default();
    let streamed = prepared.stream(chunk_rows, &mut sink, &mut |_, _| true).unwrap();
    assert_eq!(streamed.rows, held.rows);
    assert_eq!(streamed.columns, held.columns);
    let (columns, samples, points) = sink.plan.clone().unwrap();
    assert_eq!((columns, samples), (held.columns.clone(), held.rows));
    assert!(sink.chunk_rows.iter().all(|&r| r >= 1 && r <= chunk_rows), "{:?}", sink.chunk_rows);
    assert!(
        sink.chunk_rows[..sink.chunk_rows.len() - 1].iter().all(|&r| r == chunk_rows),
        "only the last chunk is short"
    );
    assert_eq!(sink.chunk_rows.iter().sum::<usize>(), held.rows);
    // Bit for bit: the same run, only kept differently.
    assert!(
        sink.data.iter().zip(&held.data).all(|(a, b)| a.to_bits() == b.to_bits()) && sink.data.len() == held.data.len()
    );
    match held.pipe_shape_m {
        Some((held_points, shape)) => {
            assert_eq!(points, held_points);
            assert_eq!(streamed.shape_points, held_points);
            assert!(
                sink.shape.iter().zip(&shape).all(|(a, b)| a.to_bits() == b.to_bits())
                    && sink.shape.len() == shape.len()
            );
        }
        None => assert!(points == 0 && sink.shape.is_empty()),
    }
}

#[test]
fn a_streamed_miner_run_is_the_held_run_in_chunks() {
    streamed_equals_held("turn_left.toml", 64);
}

#[test]
fn a_streamed_pipeline_run_is_the_held_run_in_chunks() {
    streamed_equals_held("pipe_hose_lazy_wave.toml", 100);
}

#[test]
fn a_sink_that_refuses_at_begin_stops_the_run_before_any_sample() {
    let prepared = prepare_file(&configs_dir().join("scenarios").join("straight.toml"), None).unwrap();
    let mut sink = Collected { refuse_at_begin: true, ..Default::default() };
    let mut told = 0;
    let err = prepared.stream(16, &mut sink, &mut |_, _| {
        told += 1;
        true
    });
    assert!(err.is_err());
    assert_eq!(told, 0, "no sample was taken");
    assert!(sink.chunk_rows.is_empty());
}
