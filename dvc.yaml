stages:
  synth:
    # The default data: seeded synthetic paired takes with their truth (ignored by ingest
    # when params point data.raw at your own captures).
    # Off (no takes, empty seed labels) when data.raw is another folder.
    cmd: ringside synth --out data/raw --labels ${data.labels} --raw ${data.raw}
    deps:
      - pipeline/synth
      - pipeline/ik.py
      - pipeline/bvh.py
    params:
      - synth.seed
      - synth.takes
      - synth.seconds
      - synth.fps
      - synth.seed_labels_per_class
      - synth.performers
      - synth.duration_variation
      - synth.amplitude_variation
      - synth.min_segment_s
      - synth.guard_s
      - synth.range_m
      - synth.reach_m
      - synth.max_step_in_m
      - synth.p_attack
      - synth.p_counter
      - synth.p_stagger
      - synth.heavy_attacks
      - synth.attack_weights
      - synth.transition_weights
      - synth.defense_lead_s
      - synth.offense_defense
      - synth.body
    outs:
      - data/raw
      - ${data.labels}/seed_labels.parquet
  ingest:
    cmd: ringside ingest --raw ${data.raw} --out ${data.interim}
    deps:
      - ${data.raw}
      - pipeline/ingest.py
      - pipeline/bvh.py
      - pipeline/skeleton.py
      - pipeline/take.py
      - pipeline/repro.py
    params:
      - skeletons
      - ingest.strict
    outs:
      - ${data.interim}/frames
    metrics:
      - ${data.interim}/ingest_report.json:
          cache: false
  labels:
    # Annotators' edits (the store the annotation app writes) over the generator's seed labels.
    # The store is this stage's own uncached, persistent output: the stage creates it empty
    # when missing (a fresh clone), an edit marks the stage changed, and DVC never deletes,
    # caches or restores it.
    cmd: ringside labels --labels ${data.labels}
    deps:
      - ${data.labels}/seed_labels.parquet
      - pipeline/label_store.py
    outs:
      - ${data.labels}/labels.parquet
      - ${data.labels}/labels.sqlite:
          cache: false
          persist: true
  features:
    cmd: ringside features --interim ${data.interim}
    deps:
      - ${data.interim}/frames
      - pipeline/features.py
      - pipeline/repro.py
    outs:
      - ${data.interim}/features
  segment:
    cmd: ringside segment --interim ${data.interim} --labels ${data.labels}
    deps:
      - ${data.interim}/features
      - ${data.labels}/labels.parquet
      - pipeline/segmentation.py
      - pipeline/actions.py
      - pipeline/labels.py
    params:
      - segment.threshold
      - segment.rest_ratio
      - segment.min_rest_s
      - segment.min_segment_s
      - segment.max_segment_s
      - segment.smooth_s
      - segment.cut_ratio
      - segment.cut_min_speed
      - segment.cut_max_deviation
      - segment.activity
      - segment.strikes
    outs:
      - ${data.interim}/segments.parquet
  cluster:
    cmd: ringside cluster --interim ${data.interim} --labels ${data.labels} --out data/curated
    deps:
      - ${data.interim}/features
      - ${data.interim}/frames
      - ${data.interim}/segments.parquet
      - ${data.labels}/labels.parquet
      - pipeline/clustering.py
      - pipeline/descriptors.py
      - pipeline/actions.py
      # the label suggester and the synthetic repertoire it learns from
      - pipeline/suggest.py
      - pipeline/rehearsal.py
      - pipeline/segmentation.py
      - pipeline/synth
    params:
      - segment
      - synth
      - cluster.suggest
      - cluster.n_clusters
      - cluster.k_range
      - cluster.min_cluster_size
      - cluster.pca_variance
      - cluster.method
      - cluster.affinity_neighbors
      - cluster.samples
      - cluster.seed
      - cluster.propagation
      - cluster.n_neighbors
      - cluster.alpha
      - cluster.unknown_category
      - taxonomy
    outs:
      - data/curated/actions.parquet
  interactions:
    cmd: ringside interactions --interim ${data.interim} --curated data/curated
    deps:
      - data/curated/actions.parquet
      - ${data.interim}/frames
      - pipeline/interactions.py
      - pipeline/timing_plots.py
    params:
      - interactions.window
      - interactions.contact_m
      - interactions.min_defense_confidence
      - interactions.timing_bin_s
      - interactions.timing_min_count
      - interactions.plot_bin_s
    outs:
      - data/curated/responses.parquet
      - data/curated/offense_defense.parquet
      - data/curated/plots/delays.html
    plots:
      - data/curated/plots/delays.csv:
          cache: false
          template: stacked_delays
          x: delay_s
          y: count
  graph:
    cmd: ringside graph --interim ${data.interim} --curated data/curated
    deps:
      - data/curated/actions.parquet
      - ${data.interim}/features
      - planner/motion_graph.py
      - planner/stage.py
      - pipeline/repro.py
    params:
      - graph.threshold
      - graph.neighbours
      - graph.velocity_weight
      - graph.min_gap_frames
      - graph.blend_s
    outs:
      - data/curated/action_graph.parquet
    metrics:
      - data/curated/graph_report.json:
          cache: false
  metrics:
    cmd: ringside metrics --raw ${data.raw} --interim ${data.interim} --curated data/curated --labels ${data.labels}
    deps:
      - data/curated/actions.parquet
      - data/curated/responses.parquet
      - ${data.labels}/labels.parquet
      - ${data.raw}
      - pipeline/metrics.py
      - pipeline/stages.py
    params:
      - segment.threshold
      - segment.rest_ratio
      - segment.min_rest_s
      - segment.min_segment_s
      - segment.max_segment_s
      - segment.smooth_s
      - segment.cut_ratio
      - segment.cut_min_speed
      - segment.cut_max_deviation
      - segment.activity
      - segment.strikes
      - cluster.n_clusters
      - cluster.k_range
      - cluster.min_cluster_size
      - cluster.pca_variance
      - cluster.method
      - cluster.affinity_neighbors
      - cluster.samples
      - cluster.seed
      - cluster.propagation
      - cluster.n_neighbors
      - cluster.alpha
      - cluster.suggest
      - cluster.unknown_category
      - metrics.boundary_margin_s
      - metrics.seed_counts
    metrics:
      - data/curated/metrics.json:
          cache: false
  # One stage per bout listed in params.yaml (bouts.list). summary.json is written beside the
  # declared files but not declared: it holds wall-clock search seconds, never the same bytes.
  bouts:
    foreach: ${bouts.list}
    do:
      cmd: >-
        ringside bout --a ${item.a} --b ${item.b} --seed ${item.seed} --seconds ${bouts.seconds}
        --tables data/curated --raw ${data.raw} --out data/bouts/${key} --html
      deps:
        - data/curated/actions.parquet
        - data/curated/offense_defense.parquet
        - data/curated/action_graph.parquet
        - ${data.raw}
        - planner/library.py
        - planner/styles.py
        - planner/game.py
        - planner/search.py
        - planner/kernel.py
        - planner/packed.py
        - planner/compiled.py
        - planner/decide.py
        - planner/bout.py
        - planner/bouts.py
        - planner/export.py
        - planner/footlock.py
        - pipeline/contacts.py
        - pipeline/ik.py
        - planner/animation.py
        - pipeline/stick_figure.py
      params:
        - planner
        - graph.blend_s
        - export
      outs:
        - data/bouts/${key}/bout.parquet
        - data/bouts/${key}/A.bvh
        - data/bouts/${key}/B.bvh
        - data/bouts/${key}/bout.html
  experiments:
    cmd: ringside experiments --tables data/curated --out data/bouts
    deps:
      - data/curated/actions.parquet
      - data/curated/offense_defense.parquet
      - data/curated/action_graph.parquet
      - ${data.raw}
      - planner/export.py
      - planner/footlock.py
      - pipeline/contacts.py
      - pipeline/ik.py
      - planner/library.py
      - planner/styles.py
      - planner/game.py
      - planner/search.py
      - planner/kernel.py
      - planner/packed.py
      - planner/compiled.py
      - planner/decide.py
      - planner/bout.py
      - planner/bouts.py
      - planner/verdicts.py
    params:
      - planner
      - experiments
      - graph.blend_s
      - export
    outs:
      - data/bouts/experiments.html
    metrics:
      - data/bouts/experiments.json:
          cache: false
  # The default crowd scene (crowd.scene in params.yaml). summary.json is written beside the
  # declared files but not declared: it holds wall-clock planning seconds.
  crowd:
    cmd: ringside crowd --tables data/curated --raw ${data.raw} --out data/crowd
    deps:
      - data/curated/actions.parquet
      - data/curated/offense_defense.parquet
      - data/curated/action_graph.parquet
      - ${data.raw}
      - planner/library.py
      - planner/styles.py
      - planner/game.py
      - planner/search.py
      - planner/kernel.py
      - planner/packed.py
      - planner/compiled.py
      - planner/decide.py
      - planner/bout.py
      - planner/export.py
      - planner/animation.py
      - planner/crowd.py
      - planner/crowd_scene.py
      - planner/footlock.py
      - pipeline/contacts.py
      - pipeline/ik.py
      - pipeline/stick_figure.py
      - pipeline/skeleton.py
      - pipeline/bvh.py
    params:
      - planner
      - graph.blend_s
      - export
      - crowd
    outs:
      - data/crowd/crowd.parquet
      - data/crowd/fighters
      - data/crowd/crowd.html
