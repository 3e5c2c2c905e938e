# Every tunable number of the pipeline, grouped by stage. dvc.yaml references them key by key.
data:
  raw: data/raw            # take folders; the synth stage writes the default ones here.
                           # Point at your own captures (another folder) to ingest those.
  interim: data/interim
  labels: data/labels
  jobs: 2                  # workers for batch work (takes, experiments, crowds); 1 = this process
  backend: dask            # dask (a LocalCluster of `jobs` workers), processes or inline;
                           # --scheduler tcp://HOST:PORT or RINGSIDE_SCHEDULER: a running cluster

ingest:
  strict: false            # true: the first bad take fails the stage instead of being reported

# Joint maps for rigs the name matcher cannot map: canonical joint -> the rig's joint name.
# Name one in a take.yaml with `skeleton: <name>`. Unlisted canonical joints are matched by name.
skeletons:
  example_rig:
    pelvis: Hips

segment:
  threshold: 0.4           # activity below which a local minimum is a boundary
  rest_ratio: 0.5          # activity below threshold * rest_ratio is rest ...
  min_rest_s: 0.25         # ... when it lasts this long; both its ends are boundaries
  min_segment_s: 0.15
  max_segment_s: 5.0       # longer segments are split at their quietest point
  smooth_s: 0.05
  cut_ratio: 0.3           # root speed collapsing below this share within 3 frames ...
  cut_min_speed: 0.4       # ... from above this (m/s) ...
  cut_max_deviation: 0.05  # ... with the upper body this close to neutral (m): a cut action
  activity: {pose_weight: 5.0, root_weight: 0.7, yaw_weight: 0.0, pelvis_weight: 5.0}  # turning to follow the opponent is part of the guard
  # Strikes as boundary evidence (units of the fighter's stature and limb lengths, so any
  # performer and frame rate): every strike gets a boundary within window_s on each side.
  strikes: {punch_speed: 1.5, reach: 0.9, kick_speed: 4.0, kick_height: 0.2, window_s: 0.8}

cluster:
  n_clusters: 25           # or auto (best silhouette in k_range)
  k_range: [10, 40]
  min_cluster_size: 3      # a short capture gets no more clusters than segments / this
  pca_variance: 0.98
  method: spectral         # spectral (k-means on a kNN graph's spectral embedding) or kmeans
  affinity_neighbors: 10
  samples: 8               # time samples per segment descriptor
  seed: 0
  propagation: spreading   # spreading (sklearn LabelSpreading) or knn
  n_neighbors: 20
  alpha: 0.1
  unknown_category: transition
  # Label suggestions for segments nobody labelled (label_source 'suggested'): a random
  # forest trained on a synthetic repertoire generated from this seed (the generator's
  # numbers are the synth section's), so own captures with synth off get them too; 4 takes
  # of 90 s (2 before: Hungarian accuracy with no labels, worst case, README "Quality").
  # committee: a propagated label the forest disputes loses confidence (its probability of
  # that label over its best one's): the review list then needs at most half of random's
  # segments on every seed measured (README "Annotation effort"), at the cost of a few
  # propagated defenses that no longer pass interactions' min_defense_confidence (pairs).
  # prior: propagated labels are weighed by the forest's probabilities (plus a uniform share)
  # to this power times the share of the capture's labelled segments the forest names right
  # itself: the seed labels fit the repertoire's eye to the capture, as far as they bear it out
  # (0: off; README "Quality, measured": 2.0 lifts the worst label accuracy with 1 label per
  # class most). unstruck: attacks' weight in a segment where no strike was found (the
  # detector's thresholds are real captures' and miss most synthetic strikes: 0 forbade those
  # attacks; 1 calls a step of the real dataset-1_punch_normal_001 a punch); struck: every
  # other class's weight in a segment holding one (the detector takes a fast parry for a
  # punch; 0.1 lost one of the real Boxing_Toes' 9 punches, 0.05 keeps them all).
  suggest: {seed: 1414, takes: 4, seconds: 90, fps: 60, trees: 200, committee: true, prior: 2.0,
            unstruck: 0.3, struck: 0.05}
  # opponent (off): no defense and no reaction where no segment a first reading calls an
  # attack of the opponent's comes within answer_s (a defense answers an attack, a reaction
  # follows a landed strike). True of the generator's truth, but the first reading misses
  # attacks and their answers go with them: it lowered the pairs found (README).
  evidence: {opponent: false, answer_s: 0.2}

interactions:
  window: {before_s: 0.1, after_s: 0.15}   # a defense must start in [attack start - before, impact + after]
  contact_m: 0.125         # striking wrist/toe this close to head, neck or torso = the strike landed
  min_defense_confidence: 0.6  # propagated defense labels less sure than this are left for review
  timing_bin_s: 0.05       # delay bins for the best timing
  timing_min_count: 3      # a bin needs this many answers to count
  plot_bin_s: 0.025

graph:
  threshold: 0.6           # pose match distance (RMS over standardised pose dims) for a transition
  neighbours: 8            # nearest neighbours searched per frame
  velocity_weight: 0.3     # velocities' weight against positions in the windowed pose
  min_gap_frames: 15       # a frame does not match its own neighbours in time
  blend_s: 0.1             # seconds blended across a junction when clips are stitched (#8, #19)

metrics:
  boundary_margin_s: 0.1
  seed_counts: [0, 1, 3]

# Action taxonomy: label -> category (and the striking limb of attacks). Labels not listed
# here (new ones annotators make, or cluster names) get cluster.unknown_category.
taxonomy:
  jab: {category: attack, limb: l_hand}
  cross: {category: attack, limb: r_hand}
  lead_hook: {category: attack, limb: l_hand}
  rear_hook: {category: attack, limb: r_hand}
  lead_uppercut: {category: attack, limb: l_hand}
  rear_uppercut: {category: attack, limb: r_hand}
  body_shot: {category: attack, limb: r_hand}
  front_kick: {category: attack, limb: r_foot}
  roundhouse_kick: {category: attack, limb: r_foot}
  slip_left: {category: defense}
  slip_right: {category: defense}
  parry: {category: defense}
  high_block: {category: defense}
  duck: {category: defense}
  sway_back: {category: defense}
  step_back: {category: defense}
  step_forward: {category: transition}
  step_backward: {category: transition}
  step_left: {category: transition}
  step_right: {category: transition}
  circle: {category: transition}
  guard: {category: idle}
  head_hit: {category: reaction}
  body_hit: {category: reaction}
  stagger: {category: reaction}

# The synthetic paired-sparring generator (the default data and the yardstick of every metric).
synth:
  seed: 20261214
  takes: 6
  seconds: 90
  fps: 60
  seed_labels_per_class: 3
  performers:
    A: {scale: 1.00}       # 1.78 m
    B: {scale: 0.93}       # 1.66 m
  duration_variation: 0.2  # every action's duration varies +-20%
  amplitude_variation: 0.2
  min_segment_s: 0.15
  guard_s: [0.4, 1.3]
  range_m: {min: 0.78, preferred: 0.92, max: 1.12}   # pelvis to pelvis
  reach_m: {punch: 0.62, kick: 0.78}                 # distance at which a strike connects
  max_step_in_m: 0.40
  p_attack: 0.45
  p_counter: 0.6
  p_stagger: 0.35
  heavy_attacks: [cross, rear_hook, rear_uppercut, roundhouse_kick]
  attack_weights:
    jab: 3.0
    cross: 2.0
    lead_hook: 1.2
    rear_hook: 1.0
    lead_uppercut: 0.8
    rear_uppercut: 0.8
    body_shot: 1.0
    front_kick: 0.7
    roundhouse_kick: 0.7
  transition_weights:
    guard: 3.0
    step_forward: 0.8
    step_backward: 0.8
    step_left: 0.7
    step_right: 0.7
    circle: 0.8
  # How long before impact each defense must start to work (later: the strike lands).
  defense_lead_s: {slip_left: 0.07, slip_right: 0.07, parry: 0.05, high_block: 0.06,
                   duck: 0.09, sway_back: 0.08, step_back: 0.12}
  # Offense/defense table: per attack, each defense's share ('none' = no answer) and the
  # delay (defense start minus attack start) as a truncated normal in [delay_min_s, delay_max_s].
  offense_defense:
    jab:
      slip_left: {share: 0.25, delay_mean_s: 0.07, delay_sd_s: 0.03, delay_min_s: 0.02, delay_max_s: 0.2}
      slip_right: {share: 0.20, delay_mean_s: 0.07, delay_sd_s: 0.03, delay_min_s: 0.02, delay_max_s: 0.2}
      parry: {share: 0.30, delay_mean_s: 0.06, delay_sd_s: 0.025, delay_min_s: 0.02, delay_max_s: 0.2}
      none: {share: 0.25}
    cross:
      slip_left: {share: 0.30, delay_mean_s: 0.09, delay_sd_s: 0.035, delay_min_s: 0.02, delay_max_s: 0.25}
      parry: {share: 0.20, delay_mean_s: 0.08, delay_sd_s: 0.03, delay_min_s: 0.02, delay_max_s: 0.25}
      high_block: {share: 0.25, delay_mean_s: 0.09, delay_sd_s: 0.035, delay_min_s: 0.02, delay_max_s: 0.25}
      none: {share: 0.25}
    lead_hook:
      duck: {share: 0.40, delay_mean_s: 0.10, delay_sd_s: 0.04, delay_min_s: 0.02, delay_max_s: 0.3}
      high_block: {share: 0.35, delay_mean_s: 0.11, delay_sd_s: 0.04, delay_min_s: 0.02, delay_max_s: 0.3}
      none: {share: 0.25}
    rear_hook:
      duck: {share: 0.40, delay_mean_s: 0.11, delay_sd_s: 0.04, delay_min_s: 0.02, delay_max_s: 0.3}
      high_block: {share: 0.30, delay_mean_s: 0.12, delay_sd_s: 0.04, delay_min_s: 0.02, delay_max_s: 0.3}
      none: {share: 0.30}
    lead_uppercut:
      sway_back: {share: 0.55, delay_mean_s: 0.10, delay_sd_s: 0.04, delay_min_s: 0.02, delay_max_s: 0.3}
      step_back: {share: 0.15, delay_mean_s: 0.08, delay_sd_s: 0.03, delay_min_s: 0.02, delay_max_s: 0.3}
      none: {share: 0.30}
    rear_uppercut:
      sway_back: {share: 0.55, delay_mean_s: 0.11, delay_sd_s: 0.04, delay_min_s: 0.02, delay_max_s: 0.3}
      high_block: {share: 0.15, delay_mean_s: 0.11, delay_sd_s: 0.04, delay_min_s: 0.02, delay_max_s: 0.3}
      none: {share: 0.30}
    body_shot:
      step_back: {share: 0.40, delay_mean_s: 0.08, delay_sd_s: 0.03, delay_min_s: 0.02, delay_max_s: 0.3}
      parry: {share: 0.25, delay_mean_s: 0.09, delay_sd_s: 0.035, delay_min_s: 0.02, delay_max_s: 0.3}
      none: {share: 0.35}
    front_kick:
      step_back: {share: 0.55, delay_mean_s: 0.12, delay_sd_s: 0.045, delay_min_s: 0.02, delay_max_s: 0.35}
      parry: {share: 0.20, delay_mean_s: 0.14, delay_sd_s: 0.05, delay_min_s: 0.02, delay_max_s: 0.35}
      none: {share: 0.25}
    roundhouse_kick:
      high_block: {share: 0.50, delay_mean_s: 0.16, delay_sd_s: 0.05, delay_min_s: 0.02, delay_max_s: 0.4}
      step_back: {share: 0.30, delay_mean_s: 0.15, delay_sd_s: 0.05, delay_min_s: 0.02, delay_max_s: 0.4}
      none: {share: 0.20}
  body:
    crouch: 0.94             # hip-to-ankle height as a share of leg length (knees soft)
    blade_deg: -12           # the pelvis turns this far from the opponent (orthodox stance)
    spine_base_deg: [0, 6, 6]
    neck_base_deg: [0, -6, 0]
    breath_deg: 1.2
    breath_period_s: 3.4
    stance_m: {lead: [0.11, 0.16], rear: [-0.11, -0.16]}   # (left, forward) from the centre
    foot_yaw_deg: {lead: -8, rear: 28}
    step_trigger_m: 0.06
    swing_s: 0.2
    step_lift_m: 0.05
    parry_deflect_m: 0.28
    block_stop_m: 0.2
    standoff_m: {hit: 0.07, miss: 0.15}   # wrist/ankle stop short of the target
    jitter: {angle_deg: 0.03, position_m: 0.0004}

# The planner (#7): the bout model, pruning, search budget and the fighting styles.
planner:
  min_separation_m: 0.45   # pelvis to pelvis: closer is interpenetration (pruned, penalised)
  max_turn_deg: 40         # each action may re-face the opponent by this much
  back_turn_deg: 90        # ending an action facing further away than this = turning the back
  land_threshold: 0.5      # the planner's model: a strike this likely to land lands (and cuts)
  # A fighter in guard or a transition may answer a strike this long after its launch (a
  # decision: a defense cuts its action short, or it carries on). The captures' earliest
  # answers (offense_defense delay_p10_s of the answers that worked) are 0.03-0.09 s.
  perception_s: 0.05
  counter_s: 1.0           # an attack this soon after its fighter's successful defense counters
  # How a style models its opponent: own (its own beam at every decision ahead), theirs
  # (the opponent's beam at the opponent's decisions) or nested (a fighter who looks further
  # ahead than its opponent plays out the opponent's own search, horizon and beam, at each
  # of the opponent's decisions; the other fighter models as own). The decider's horizon
  # ends every line. Against a 1-s fighter, own made a 3-s one cautious (it met a 3-s
  # opponent in its tree): at most 90% at 3 s on six tables of ten; nested, 100% at 3 s on
  # all eleven tables tried, claim 2 on ten, at 2.7 times the experiments' time
  # (docs/foresight.md: 2026-12-21, fourth round).
  opponent_model: nested
  # nested: where the opponent's search that the decider plays out ends: own (its whole
  # horizon, past the decider's where it reaches further) or decider (no later than the
  # decider's horizon: nothing in the decider's head looks further ahead than the decider).
  # decider halves the experiments' nested bouts (docs/foresight.md: 2026-12-21, sixth round).
  reply_horizon: decider
  # How the planner models a strike's outcome: threshold (it lands, and cuts, when its chance
  # is >= land_threshold) or chance (inside chance_band the search takes the expected value
  # over landing and missing; outside it, the threshold). Measured on nine tables, chance
  # lifts the horizon curve (claim 6 on seven against five) and loses claim 2's defending
  # half (three against six), as many claims, at twice the planning time; on a tenth, drawn
  # after, it held one claim fewer (docs/foresight.md).
  landing_model: threshold
  chance_band: [0.1, 0.9]
  # A strike launched but not landed when a line of the search reaches the horizon:
  # expected (the leaf counts what resolving it would: its expected damage, what the
  # victim's defense as it stands avoids) or ignore (it counted for nothing).
  horizon_strikes: expected
  # What happens t seconds after a decision counts 0.5 ** (t / half-life) in its search (0:
  # all in full). The world draws outcomes and the opponent searches its own way, so a long
  # line's far end is its least sure part; counted in full, it drowned what a longer horizon
  # sees (docs/foresight.md: the horizon curve with and without). The half-life is
  # the decider's: its style's half_life_s if it has one, else half_life_share of its horizon
  # (> 0), else half_life_s. One half-life for every horizon (share 0) counted a 3-s line's
  # last second at 1/64-1/16, so the horizon curve flattened past 1.5 s; half the horizon
  # keeps the 1-s style's 0.5 s (docs/foresight.md: 2026-12-20).
  half_life_s: 0.5
  half_life_share: 0.5
  # Who decides first when both fighters are due at one instant (the bell, two actions ending
  # together; also whose strike resolves first when two land together): A or B. The second
  # decider sees the first's choice and answers it, an edge the experiments alternate.
  first_at_ties: A
  # The ring (m): a fighter's pelvis ending an action further than this from the ring's
  # centre (the midpoint of the start) costs F_loc as overlapping the other does (2.8: the
  # ropes of a 6.1-m, 20-ft ring). 0: no ring, as in the seed paper. With 2.8 the outboxer
  # is cut off at the ropes (0.82 m from the infighter, not 1.0;
  # docs/foresight.md), so the experiments keep 0.
  ring_m: 0
  # The categories whose action a fighter may cut short to answer a strike: idle, transition,
  # defense. The issue's rule is guard or transition; with answers from a guard only, the
  # horizon curve reached 95-100% at 3 s on two tables and 55-82.5% on a third
  # (docs/foresight.md), so the default stays.
  answer_from: [idle, transition]
  reach_m: {l_hand: 0.66, r_hand: 0.66, l_foot: 0.82, r_foot: 0.82}   # pelvis to pelvis
  reach_soft_m: 0.12       # the chance of landing falls to 0 this far beyond reach
  range_sd_m: 0.2          # F_loc: width of the preferred-range bump
  face_weight: 0.5         # F_loc: facing the opponent against being at range
  overlap_penalty: 5.0     # F_loc: per share of min_separation_m the bodies overlap
  duration_cost: 0.3       # F_control: per second of action
  usage_cost: 0.05         # F_control: per earlier use of the same label in the search
  damage: {jab: 1.0, cross: 1.6, lead_hook: 1.4, rear_hook: 1.8, lead_uppercut: 1.4,
           rear_uppercut: 1.8, body_shot: 1.3, front_kick: 1.5, roundhouse_kick: 2.2}
  default_damage: 1.0      # attacks the table above does not list (annotators' new labels)
  reactions: {body_shot: body_hit, front_kick: body_hit, roundhouse_kick: stagger}
  default_reaction: head_hit
  # Per decision. Nodes keep bouts the same on any machine; a time limit (seconds, > 0) makes
  # them depend on the machine's speed, so it is off (0) by default. deepen: iterative
  # deepening under the node budget (a time limit always deepens); off (the default), one
  # search to the horizon: over whole bouts it visits 65-67% of minimax's nodes with the
  # styles' beams against 126-209% when deepening (README "The planner, measured"). table_entries
  # bounds the compiled engine's transposition tables (two of them, 64 bytes an entry). hints:
  # each decision tries first the moves the previous decision found best (the trees overlap;
  # the same bouts with fewer nodes). 100,000 nodes: a long decision at [12, 8, 4, 2] took up
  # to 13,600 on the default tables but ran out of 20,000 on small ones. A search that runs
  # out answers with the deepest iterative-deepening search that fits in a budget of its own
  # (it fell back to the first legal move before).
  budget: {nodes: 100000, seconds: 0, deepen: false, table_entries: 262144, hints: true}
  # A style: horizon (s), preferred range (m, pelvis to pelvis), the objective's weights, and
  # beam: the moves kept at each decision ahead after pruning (best immediate effect first;
  # the last width holds after). No line ends in a width-1 (greedy) rollout: every tail is 2
  # or more. The long style looks further and wider: docs/foresight.md says what
  # each of the two does.
  styles:
    short: {horizon_s: 1.0, range_m: 0.8, wl: 1.0, wf: 1.0, wc: 1.0, beam: [6, 4, 2, 2]}
    long: {horizon_s: 3.0, range_m: 0.8, wl: 1.0, wf: 1.0, wc: 1.0, beam: [12, 8, 4, 2]}
    outboxer: {horizon_s: 2.0, range_m: 1.25, wl: 1.5, wf: 0.7, wc: 1.0, beam: [8, 6, 3, 2]}
    infighter: {horizon_s: 2.0, range_m: 0.7, wl: 0.8, wf: 1.5, wc: 0.6, beam: [8, 6, 3, 2]}

# Bouts the `bouts` stage generates (each into data/bouts/<id>/) and the paper's experiments.
bouts:
  seconds: 30
  html: true               # also write the standalone plotly animation bout.html
  list:
    long_vs_short: {a: long, b: short, seed: 1}
    outboxer_vs_infighter: {a: outboxer, b: infighter, seed: 2}

experiments:
  bouts: 40                # per matchup and per point of the horizon curve; sides alternate
  seconds: 30
  seed: 1000
  # Whose actions the two fighters play, alternating every second bout: same (both play A's,
  # then both B's) or crossed (one A's and one B's, then swapped). Crossed, the fighter with
  # performer A's actions out-hit in 95% of infighter pairs and 83% of long pairs whatever
  # the styles (A's strikes land sooner); same keeps that edge out of every style comparison.
  performers: same
  # Who decides first at ties (planner.first_at_ties): alternate (every fourth bout, so each
  # side and performers cell has both orders) or A or B in every bout. Always A, the long
  # pair's side B out-hit in 60-71% of its decided bouts on four of six tables.
  ties: alternate
  matchups:
    short_vs_short: [short, short]
    long_vs_short: [long, short]
    long_vs_long: [long, long]
    outboxer_vs_infighter: [outboxer, infighter]
    infighter_vs_infighter: [infighter, infighter]
  # The horizon curve: horizon_style at each horizon against horizon_against at
  # horizon_against_s, both with horizon_style's beam: the two differ in the horizon alone
  # (the 1-s point is a mirror matchup). The long style's beam: with the short style's
  # [6, 4, 2, 2] the tail is width 2 from the third decision on and the curve is flatter
  # (docs/foresight.md).
  horizons: [0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
  horizon_style: long
  horizon_against: long
  horizon_against_s: 1.0

# Writing a bout's motion (planner/export.py) after the clips are stitched.
export:
  # Foot contacts come from the source takes: a foot enters contact under height_on_m (its
  # lower joint above its resting height) and speed_on_mps (horizontal), leaves it above
  # height_off_m or speed_off_mps, and contacts shorter than min_contact_s are dropped.
  # lock: while in contact the foot's place on the floor and its heading stay fixed (legs by
  # two-bone IK, blend_s into and out of each lock, the pelvis lowered only where a locked
  # foot would need the leg longer than max_extension of its length); between two contacts
  # the toe clears the floor by swing_lift_m (sine arc, at most half the way it travels), so
  # a step squashed at a junction steps instead of shuffling; where a foot must go from one
  # lock to the next faster than step_speed_mps on average, the locks let go earlier and
  # catch later; two locks closer than min_contact_s in time and merge_m in place are one.
  # anchor: a lock holds the foot where its contact starts (start) or at the
  # middle of where the clip has it during the contact (mean: half the drift either side).
  # floor_m: the skate metric's height H (weight 2 - 2^(h/H) below it) and "on the floor"
  # for contact speeds.
  feet: {lock: true, height_on_m: 0.03, height_off_m: 0.05, speed_on_mps: 0.25,
         speed_off_mps: 0.5, min_contact_s: 0.1, blend_s: 0.1, anchor: mean,
         max_extension: 0.98, swing_lift_m: 0.05, step_speed_mps: 1.5, merge_m: 0.05,
         floor_m: 0.03}

# Crowd scenes (`ringside crowd`): pairs fighting side by side, each in its own area.
crowd:
  clearance_m: 1.5         # fighters of different pairs never closer than this (pelvis to pelvis)
  area_m: 7.0              # the disc each pair fights in (diameter); a bout leaving it is replanned
  attempts: 8              # bouts planned per pair (seeds drawn in turn) before the crowd fails
  scene:                   # the `crowd` DVC stage's scene
    fighters: 16
    arena_m: [24, 24]
    styles: "long:1,short:1,outboxer:1,infighter:1"
    seconds: 20
    seed: 18
    show_pair: 0
