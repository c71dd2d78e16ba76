import numpy as np
import pytest
import torch
from torchrl.envs import check_env_specs

from envs import ALL_ENVS, make_config, make_env
from envs.task_space import TaskSpaceConfig


@pytest.mark.parametrize("name", ALL_ENVS)
def test_check_env_specs_batched(name):
    env = make_env(name, num_worlds=3)
    check_env_specs(env, seed=0)


@pytest.mark.parametrize("name", ALL_ENVS)
def test_same_seed_same_rollout(name):
    def run():
        torch.manual_seed(0)  # random actions come from torch's generator
        env = make_env(name, num_worlds=2)
        env.set_seed(7)
        return env.rollout(5, break_when_any_done=False)

    a, b = run(), run()
    assert torch.equal(a["next", "observation"], b["next", "observation"])
    assert torch.equal(a["action"], b["action"])


@pytest.mark.parametrize("name", ALL_ENVS)
def test_reward_terms_sum_to_reward(name):
    env = make_env(name, num_worlds=3)
    env.set_seed(0)
    td = env.rollout(4, break_when_any_done=False)
    assert set(td["next", "reward_terms"].keys()) == set(env.REWARD_TERMS)
    terms = torch.cat([td["next", "reward_terms", k] for k in env.REWARD_TERMS], dim=-1)
    w = torch.tensor(env.cfg.reward.reward_weights, dtype=torch.float32)
    assert torch.allclose((terms * w).sum(-1, keepdim=True), td["next", "reward"], atol=1e-6)


def test_partial_reset_only_masked_worlds():
    env = make_env("rabbit", num_worlds=3)
    env.set_seed(0)
    td = env.reset()
    for _ in range(3):
        td = env.step(env.rand_action(td))["next"]
    before = [w.d.qpos.copy() for w in env.worlds]
    steps_before = td["info", "episode_step"].clone()
    mask = torch.tensor([[False], [True], [False]])
    out = env.reset(td.clone().set("_reset", mask))
    assert np.array_equal(env.worlds[0].d.qpos, before[0])
    assert np.array_equal(env.worlds[2].d.qpos, before[2])
    assert not np.array_equal(env.worlds[1].d.qpos, before[1])
    assert out["info", "episode_step"][1].item() == 0
    assert out["info", "episode_step"][0].item() == steps_before[0].item()


def test_nan_action_raises_naming_key():
    env = make_env("rabbit", num_worlds=2)
    td = env.reset()
    td["action"] = torch.tensor([[0.1, 0.0, 0.0, 0.0], [float("nan"), 0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="'action'.*worlds \\[1\\]"):
        env.step(td)


def test_out_of_range_action_clipped_and_counted():
    env = make_env("rabbit", num_worlds=1)
    td = env.reset()
    td["action"] = torch.tensor([[5.0, 0.0, -3.0, 0.0]])
    out = env.step(td)["next"]
    assert out["info", "clipped"].item() == 2


def test_unknown_config_key_rejected():
    with pytest.raises(ValueError, match="unknown TaskSpaceConfig keys \\['speedrange'\\]"):
        make_config("rabbit", speedrange=(0, 1))
    with pytest.raises(ValueError, match="unknown robot 'digit2'"):
        TaskSpaceConfig.for_robot("digit2")
    with pytest.raises(ValueError, match="speed_range"):
        make_config("rabbit", speed_range=(1.0, -1.0))


def test_env_configs_are_composed_of_shared_parts_and_serialize_flat():
    """Every env config holds the same parts (commands, episode, terrain, reward; envs/config.py),
    each checking its own fields for every env; configs still take flat keys and serialize flat,
    so a recipe.json written before the parts (the Digit paper run's, 2026-12-20) reads back equal
    and its resume compares equal."""
    import json  # noqa: PLC0415
    from pathlib import Path  # noqa: PLC0415

    from envs.config import Commands, Episode, Reward, Terrain, flat_keys  # noqa: PLC0415
    from tsl_rl.train import config_to_dict  # noqa: PLC0415

    parts = {"commands": Commands, "episode": Episode, "terrain": Terrain, "reward": Reward}
    for name in ALL_ENVS:
        cfg = make_config(name, episode_steps=7, speed_ramp_prob=0.5, slope_range_deg=(0.0, 5.0))
        assert all(isinstance(getattr(cfg, k), c) for k, c in parts.items()), name
        got = (cfg.episode.episode_steps, cfg.commands.speed_ramp_prob, cfg.terrain.slope_range_deg)
        assert got == (7, 0.5, (0, 5)), name
        d = config_to_dict(cfg)
        assert not set(parts) & set(d) and set(d) == set(flat_keys(cfg)), name
        with pytest.raises(ValueError, match="speed_ramp_s"):
            make_config(name, speed_ramp_s=(0.0, 1.0))
        with pytest.raises(ValueError, match="ticks_per_step and episode_steps"):
            make_config(name, episode_steps=0)

    def tuples(v):
        return tuple(tuples(x) for x in v) if isinstance(v, list) else v

    rec = json.loads((Path(__file__).resolve().parents[1] / "results/digit_ppo/paper_s1/recipe.json").read_text())
    old = rec["train_env"]
    flat = {k: tuples(v) for k, v in old.items() if not isinstance(v, dict) and k != "robot"}
    assert {"speed_range", "episode_steps", "slope_range_deg", "reward_weights"} <= set(flat)

    def known(new, ref):  # new's entries at ref's keys: fields added since (at their defaults) dropped
        return {k: known(v, ref[k]) if isinstance(v, dict) else v for k, v in new.items() if k in ref}

    now = config_to_dict(make_config("digit", **flat))
    assert known(now, old) == old
    assert now["tsid"]["compiled_qp"] == "eiquadprog" and "compiled_qp" not in old["tsid"]  # added 2026-12-22


def test_every_registered_env_names_its_robot_and_the_robot_its_traits():
    """The registry says which robot each env drives (ENV_ROBOT, checked against the env's own
    config) and what the recipes need to know about it (RobotTraits: lateral commands, network
    width, low level name, training slopes), so recipes need not branch on robot names."""
    import pytest  # noqa: PLC0415

    import envs  # noqa: PLC0415

    assert set(envs.ENV_ROBOT) == set(envs.REGISTRY)
    for name in envs.REGISTRY:
        cfg = envs.make_config(name)
        assert cfg.robot == envs.robot_of(name), name
        traits = envs.robot_traits(name)
        assert traits.lateral == hasattr(cfg, "speed_range_y"), name  # only 3D envs take a lateral command
        lo, hi = traits.train_slopes_deg
        assert lo <= hi and traits.hidden in (128, 256) and traits.reference_gait_speed > 0
    assert envs.robot_traits("digit").low_level == "TSID" and envs.robot_traits("rabbit_real").low_level == "FL"
    for name in envs.REGISTRY:  # the physics_dt trait is each env's compiled timestep (hl_period reads it)
        core = envs.make_core(name, num_worlds=1)
        assert envs.robot_traits(name).physics_dt == float(core.model.opt.timestep), name
        assert envs.hl_period(name) == core.dt_hl, name
    assert envs.hl_period("walker2d", physics_dt=0.0005, ticks_per_step=60) == 0.03
    with pytest.raises(ValueError, match="unknown env 'cassie'"):
        envs.robot_of("cassie")


TOY_LEG = """
      <body name="thigh_{s}">
        <joint name="hip_{s}" type="hinge" axis="0 1 0" range="-2.0 2.0"/>
        <inertial pos="0 0 -0.1" mass="4" diaginertia="0.15 0.15 0.01"/>
        <geom name="thigh_{s}" type="capsule" fromto="0 0 0 0 0 -0.35" size="0.005"/>
        <body name="shin_{s}" pos="0 0 -0.35">
          <joint name="knee_{s}" type="hinge" axis="0 1 0" range="0 2.5"/>
          <inertial pos="0 0 -0.15" mass="2" diaginertia="0.06 0.06 0.01"/>
          <geom name="shin_{s}" type="capsule" fromto="0 0 0 0 0 -0.34" size="0.005"/>
          <geom name="foot_{s}" type="sphere" pos="0 0 -0.345" size="0.005"/>
          <site name="foot_{s}" pos="0 0 -0.345" size="0.006"/>
        </body>
      </body>"""
TOY_XML = """<mujoco model="toy">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <default>
    <joint armature="0.4" damping="0" limited="true"/>
    <geom contype="1" conaffinity="0" condim="3" friction="1 0.005 0.0001" solref="0.005 1"/>
    <motor ctrllimited="true" ctrlrange="-100 100"/>
  </default>
  <worldbody>
    <body name="ground" mocap="true">
      <geom name="floor" type="plane" size="0 0 0.1" contype="0" conaffinity="1"/>
    </body>
    <body name="torso" pos="0 0 0.7">
      <joint name="rootx" type="slide" axis="1 0 0" armature="0" limited="false"/>
      <joint name="rootz" type="slide" axis="0 0 1" armature="0" limited="false"/>
      <joint name="rooty" type="hinge" axis="0 1 0" armature="0" limited="false"/>
      <inertial pos="0 0 0.2" mass="10" diaginertia="0.6 0.6 0.01"/>
      <geom name="torso" type="capsule" fromto="0 0 0 0 0 0.5" size="0.005"/>
      <site name="base" pos="0 0 0" size="0.01"/>""" + "".join(TOY_LEG.format(s=s) for s in "lr") + """
    </body>
  </worldbody>
  <actuator>
    <motor name="hip_l" joint="hip_l"/><motor name="knee_l" joint="knee_l"/>
    <motor name="hip_r" joint="hip_r"/><motor name="knee_r" joint="knee_r"/>
  </actuator>
</mujoco>
"""


@pytest.fixture
def toy_walker(tmp_path):
    """A planar kneed walker that is not in the repository (22 kg, 0.35 m thighs and shins, point
    feet), added the way a new robot is: its MJCF, its RobotConstants, register_robot (the generic
    MJCF builder) and register_task_space_env. Unregistered afterwards."""
    import envs  # noqa: PLC0415
    from envs import robots  # noqa: PLC0415
    from envs.robots.spec import RobotConstants  # noqa: PLC0415

    (tmp_path / "toy.xml").write_text(TOY_XML)
    robot = RobotConstants(
        name="toy", model_file=str(tmp_path / "toy.xml"), total_mass=22.0, base_site="base", torso_body="torso",
        foot_bodies=("shin_l", "shin_r"), foot_sites=("foot_l", "foot_r"), foot_geoms=("foot_l", "foot_r"),
        flat_feet=False, actuators=("hip_l", "knee_l", "hip_r", "knee_r"), torque_limit=100.0,
        nominal_base_height=0.61, step_duration=0.35, swing_clearance=0.05, stance_half_spread=0.05,
        action_low=(-0.4, 0.0, -0.3, -0.08), action_high=(0.4, 0.0, 0.3, 0.04),
        fl_kp=(400.0, 400.0, 900.0, 900.0), fl_kd=(40.0, 40.0, 60.0, 60.0), pitch_limit=1.0, min_base_height=0.42,
        variants={"ideal": {}}, ik_seed={"hip_l": -0.3, "knee_l": 0.6, "hip_r": -0.3, "knee_r": 0.6},
        shank_length=0.35, max_slope_deg=20.0)
    robots.register_robot(robot)
    envs.register_task_space_env("toy", "toy", envs.RobotTraits(lateral=False, hidden=128, low_level="FL",
                                                                train_slopes_deg=(0.0, 0.0), reference_gait_speed=0.5))
    yield "toy"
    for table in (envs.REGISTRY, envs.ENV_ROBOT, envs.ROBOT_TRAITS, robots.ROBOTS, robots.BUILDERS):
        table.pop("toy", None)


def test_a_new_planar_robot_is_its_constants_model_and_one_registration(toy_walker):
    """Adding a planar robot needs no edit of the package: the toy walker, registered at run time,
    walks 9 s at 0.5 m/s under the ALIP planner and the compiled FL without a fall, within
    0.05 m/s of the command over the last 5 s; its slope limit and duplicate names are checked."""
    import numpy as np  # noqa: PLC0415
    import pytest  # noqa: PLC0415

    import envs  # noqa: PLC0415
    from envs.robots import register_robot  # noqa: PLC0415
    from tsl_rl.metrics import speed_tracking  # noqa: PLC0415
    from tsl_rl.planners import alip_planner_for  # noqa: PLC0415
    from tsl_rl.rollout import rollout  # noqa: PLC0415

    env = envs.make_env(toy_walker, num_worlds=3, speed_range=(0.5, 0.5), speed_resample_prob=0.0)
    assert abs(float(env.model.body_subtreemass[env.task.torso_body]) - 22.0) < 1e-9
    logs = rollout(env, alip_planner_for(env), 300, seed=0)
    assert len(logs["done"]) == 300 and not logs["terminated"].any()
    st = speed_tracking(logs, env.dt_hl, env.window, 0.0, 0.5)
    assert np.all(st["mean_abs_err"] < 0.05), st["mean_abs_err"]
    assert logs["info/step_count"][-1, :, 0].min() >= 20  # it steps: 9 s of 0.35 s steps
    with pytest.raises(ValueError, match="outside"):
        envs.make_config(toy_walker, slope_range_deg=(0.0, 25.0))
    with pytest.raises(ValueError, match="already registered"):
        register_robot(envs.robots.ROBOTS["toy"])
    with pytest.raises(ValueError, match="not registered"):
        envs.register_task_space_env("toy2", "nobody", envs.robot_traits("toy"))


def test_a_registration_checks_its_inputs_by_name():
    """Registering an env checks what it is given now, not at the first make_env: a bad default
    (an unknown key, the robot's max_slope_deg), a class path without ':'; an env's fixed default
    (rabbit_real's variant) cannot be overridden; a robot's constants need a slope limit in
    (0, 90) deg and PD gains of matching lengths."""
    import dataclasses  # noqa: PLC0415

    import envs  # noqa: PLC0415
    from envs import robots  # noqa: PLC0415

    with pytest.raises(ValueError, match="unknown TaskSpaceConfig keys"):
        envs.register_task_space_env("bad", "rabbit", bogus=1)
    with pytest.raises(ValueError, match="max_slope_deg is the robot's constant"):
        envs.register_task_space_env("bad", "rabbit", max_slope_deg=20.0)
    with pytest.raises(ValueError, match="module:Class"):
        envs.register_env("bad", "rabbit", "TaskSpaceEnv", lambda **kw: None)
    with pytest.raises(TypeError):  # replace is keyword-only: a positional 4th argument is refused
        envs.register_task_space_env("bad", "rabbit", None, 20.0)
    assert "bad" not in envs.REGISTRY
    with pytest.raises(ValueError, match="fixes \\['variant'\\]"):
        envs.make_config("rabbit_real", variant="ideal")
    rabbit = robots.get_robot("rabbit")
    for field, value in (("max_slope_deg", 0.0), ("max_slope_deg", 120.0), ("joint_pd_gains", ((1.0, 2.0), (1.0,)))):
        with pytest.raises(ValueError, match=field):
            robots.register_robot(dataclasses.replace(rabbit, name="bad", **{field: value}))
    assert "bad" not in robots.ROBOTS


def test_the_reference_gait_recorder_takes_a_new_planar_robot_as_it_is(toy_walker, tmp_path):
    """recipes/make_reference_gait.py reads the robot's registered traits (its recording settings,
    its planner from the env), so the toy walker registered at run time records a walking cycle:
    two steps, left touchdown to left touchdown, at about the command; the planar core's `stance`
    (what the recorder reads per tick) is the same on the compiled and the Python FL."""
    import make_reference_gait  # noqa: PLC0415  (pytest's pythonpath holds recipes/)

    from envs.reference_gait import load_reference  # noqa: PLC0415
    from tsl_rl.planners import alip_planner_for  # noqa: PLC0415

    text = make_reference_gait.record(toy_walker, 0.5, 4.0, 50)
    (tmp_path / "toy_reference.csv").write_text(text)
    ref = load_reference(toy_walker, tmp_path / "toy_reference.csv")
    assert ref.qpos.shape[0] == 50
    assert 2 * 0.8 * 0.35 <= ref.cycle_duration <= 2 * 1.05 * 0.35, ref.cycle_duration  # two touchdown-ended steps
    assert abs(ref.speed - 0.5) < 0.1, ref.speed
    stances = []
    for ll in ("fast", "reference"):
        env = make_env(toy_walker, num_worlds=2, speed_range=(0.5, 0.5), speed_resample_prob=0.0, low_level=ll)
        planner = alip_planner_for(env)
        env.set_seed(0)
        td = env.reset()
        seen = []
        for _ in range(40):
            td = env.step(planner(td))["next"]
            seen.append(env.stance.copy())
        stances.append(np.array(seen))
    assert stances[0].dtype.kind == "i" and stances[0].shape == (40, 2)
    assert set(np.unique(stances[0])) == {0, 1}  # both legs stand
    np.testing.assert_array_equal(stances[0], stances[1])
    import dataclasses  # noqa: PLC0415

    import envs  # noqa: PLC0415

    traits = envs.ROBOT_TRAITS[toy_walker]
    assert traits.reference_recording == dict(envs.PLANAR_RECORDING)  # the default: a noiseless start
    envs.ROBOT_TRAITS[toy_walker] = dataclasses.replace(traits, reference_recording={"low_level": "fast"})
    try:  # a compiled loop never calls the per-tick recorder: refused by name
        with pytest.raises(ValueError, match="'fast' is a compiled loop with no per-tick hook"):
            make_reference_gait.record(toy_walker, 0.5, 1.0, 50)
    finally:
        envs.ROBOT_TRAITS[toy_walker] = traits
    import acceptance  # noqa: PLC0415

    assert acceptance.table_for(toy_walker).func is acceptance.planar_table  # a planar robot's acceptance


def test_a_planar_low_level_is_one_registration():
    """envs.register_low_level adds a tick controller by name: the Python per-tick loop calls it
    30 times per HL step (here a wrapper around the FL that counts its calls, so the walk is the
    reference FL's); an unknown name is refused with the choices."""
    import pytest  # noqa: PLC0415

    import envs  # noqa: PLC0415
    from envs import low_level as ll  # noqa: PLC0415
    from tsl_rl.control.fl import FeedbackLinearization  # noqa: PLC0415

    class CountingFL(FeedbackLinearization):
        calls = 0

        def __call__(self, *args):
            CountingFL.calls += 1
            return super().__call__(*args)

    envs.register_low_level("counting_fl", lambda c: CountingFL(c.model, c.task, c.cfg.fl), controller="FL")
    try:
        assert ll.low_level("counting_fl").controller == "FL" and not ll.low_level("counting_fl").compiled
        env = envs.make_env("rabbit", num_worlds=2, low_level="counting_fl")
        ref = envs.make_env("rabbit", num_worlds=2, low_level="reference")
        outs = []
        for e in (env, ref):
            e.set_seed(3)
            td = e.reset()
            td["action"] = torch.zeros(2, 4)
            outs.append(e.step(td)["next", "observation"])
        assert CountingFL.calls == 2 * 30 and torch.equal(outs[0], outs[1])
        with pytest.raises(ValueError, match="already registered"):
            envs.register_low_level("idqp", lambda c: None)
        with pytest.raises(ValueError, match="low_level must be one of"):  # a planar one is not Digit's
            envs.make_config("digit", low_level="counting_fl")
    finally:
        ll.unregister_low_level("counting_fl")
    with pytest.raises(ValueError, match="low_level must be one of"):
        envs.make_config("rabbit", low_level="counting_fl")
    assert envs.low_levels(ll.PLANAR) == ("fast", "reference", "idqp")
    assert envs.low_levels(ll.SPATIAL) == ("compiled", "python")
    assert {n: s.controller for n, s in envs.LOW_LEVELS.items()} == {
        "fast": "FL", "reference": "FL", "idqp": "ID-QP", "compiled": "TSID", "python": "TSID"}
    assert envs.per_tick_low_level("fast") == "reference" and envs.per_tick_low_level("compiled") == "compiled"


def test_a_low_level_answers_one_interface_and_a_forwarding_wrapper_is_refused():
    """Every built-in low level answers tsl_rl.control.interface's control(world, stance,
    references): the planar FL through it gives its __call__'s torques. A wrapper that only
    forwards attributes (so that `control` would reach the wrapped controller and bypass it) is
    refused when set on a core, and so is a factory's non-controller, each naming the low level."""
    import pytest  # noqa: PLC0415

    import envs  # noqa: PLC0415
    from envs import low_level as ll  # noqa: PLC0415
    from tsl_rl.control.interface import PlanarReferences  # noqa: PLC0415

    env = envs.make_env("rabbit", num_worlds=1, low_level="reference")
    env.set_seed(0)
    env.reset()
    w, g = env.worlds[0], env.gaits[0]
    y, yd, ydd = (np.array(a, float) for a in g.advance(0.0))
    u_call, _ = env.controller(w.d, g.stance, w.normal, y, yd, ydd)
    u_iface, _ = env.controller.control(w, g.stance, PlanarReferences(y, yd, ydd))
    assert np.array_equal(u_call, u_iface)

    class Forwarding:
        def __init__(self, ctl):
            self.ctl = ctl

        def __getattr__(self, name):
            return getattr(self.ctl, name)

    with pytest.raises(TypeError, match="'reference'.*control"):
        env.controller = Forwarding(env.controller)
    envs.register_low_level("not_a_controller", lambda c: (lambda *a: (np.zeros(4), 0)))
    try:
        with pytest.raises(TypeError, match="'not_a_controller'"):
            envs.make_env("rabbit", num_worlds=1, low_level="not_a_controller")
    finally:
        ll.unregister_low_level("not_a_controller")


def test_a_digit_low_level_is_one_registration():
    """The same for Digit: a registered 3D tick controller (a call-counting Python TSID) runs in
    SpatialCore's Python tick loop, and walks exactly as the Python TSID does."""
    import envs  # noqa: PLC0415
    from envs import low_level as ll  # noqa: PLC0415

    calls = []

    def counting_tsid(core):
        tsid = ll.LOW_LEVELS["python"].build(core)

        class Counting:
            def control(self, *args):
                calls.append(1)
                return tsid.control(*args)

            def __getattr__(self, name):  # last_fallback, reset ...
                return getattr(tsid, name)

        return Counting()

    envs.register_low_level("counting_tsid", counting_tsid, controller="TSID", dims=ll.SPATIAL)
    try:
        outs = []
        for name in ("counting_tsid", "python"):
            core = envs.make_core("digit", num_worlds=1, low_level=name)
            core.seed_np(4)
            core.reset_np()
            outs.append(core.step_np(np.array([[0.05, -0.15, 0.0, 0.0]]))[0])
        assert len(calls) == 30 and np.array_equal(outs[0], outs[1])
    finally:
        ll.unregister_low_level("counting_tsid")


@pytest.mark.parametrize("name", ["rabbit", "digit"])
def test_slope_flat_prob_puts_that_fraction_of_episodes_on_flat_ground(name):
    """Terrain.slope_flat_prob: each episode is flat with that probability, else on a slope drawn
    from slope_range_deg; at 0 (the default) no extra number is drawn, so the slopes of a run
    without it are the ones drawn before the field existed; outside [0, 1] is an error naming it."""
    def slopes(**kw):
        env = make_env(name, num_worlds=40, slope_range_deg=(2.0, 10.0), **kw)
        env.set_seed(11)
        env.reset()
        return np.rad2deg(env.alpha.copy())

    base, none, half, every = slopes(), slopes(slope_flat_prob=0.0), slopes(slope_flat_prob=0.5), slopes(
        slope_flat_prob=1.0)
    assert np.array_equal(base, none) and np.all((base >= 2.0) & (base <= 10.0))
    assert np.all(every == 0.0)
    flat = half == 0.0
    assert 8 <= flat.sum() <= 32 and np.all((half[~flat] >= 2.0) & (half[~flat] <= 10.0))
    with pytest.raises(ValueError, match=r"slope_flat_prob must be in \[0, 1\], got 1.5"):
        make_config(name, slope_flat_prob=1.5)


@pytest.mark.parametrize("name", ALL_ENVS)
def test_training_pushes_push_the_base_within_their_ranges(name):
    """Pushes (push_prob > 0): each world that no push acts on starts one, a horizontal force in
    push_force_range on the base body for a duration in push_duration_s, which moves the robot
    against the same rollout unpushed; a push is never restarted while it acts; off (the default)
    nothing is drawn. Bad values are errors that name them."""
    def run(**kw):
        env = make_env(name, num_worlds=2, slope_range_deg=(0.0, 0.0), **kw)
        env.set_seed(5)
        td = env.reset()
        mid = (env.action_spec.space.low + env.action_spec.space.high) / 2
        windows = []
        for _ in range(4):
            td["action"] = mid.expand(2, -1).clone()
            td = env.step(td)["next"]
            windows.append([w.push_window for w in env.worlds])
        return env, td, windows

    plain, td0, _ = run()
    pushed, td1, windows = run(push_prob=1.0, push_force_range=(150.0, 200.0), push_duration_s=(0.2, 0.3))
    for w in pushed.worlds:
        assert 150.0 <= w.push_force[0] <= 200.0 and w.push_force[1] == w.push_force[2] == 0.0
    first = windows[0]
    for t0, t1 in first:  # started at the first HL step, lasting 0.2-0.3 s
        assert abs(t0) < 1e-9
        assert 0.2 <= t1 - t0 <= 0.3
    assert windows[1] == first  # still acting after one HL step (30 ms): not restarted
    assert all(w.push_window == (0.0, 0.0) for w in plain.worlds)
    assert not torch.allclose(td0["info", "base_pos"], td1["info", "base_pos"]), "the push moved nothing"
    for bad, match in ((dict(push_prob=1.5), r"push_prob must be in \[0, 1\], got 1.5"),
                       (dict(push_duration_s=(0.0, 1.0)), "push_duration_s must be"),
                       (dict(push_force_range=(50.0, -50.0)), "push_force_range must be")):
        with pytest.raises(ValueError, match=match):
            make_config(name, **bad)


def test_env_factory_is_picklable_validates_early_and_needs_no_learning_code():
    """envs.EnvFactory builds a registered env in a worker; a bad override fails where it is made,
    and neither building the env nor the factory imports the trainer (README.md's Layout directions: the
    learning code wraps the env, tsl_rl.train.TrainingEnvFactory, not the other way round)."""
    import pickle
    import subprocess
    import sys

    from envs import EnvFactory

    env = pickle.loads(pickle.dumps(EnvFactory("rabbit", num_worlds=2, episode_steps=5)))()
    assert env.batch_size == torch.Size([2]) and env.cfg.episode.episode_steps == 5
    with pytest.raises((ValueError, TypeError), match="no_such_key"):
        EnvFactory("rabbit", no_such_key=1)
    code = ("import sys; from envs import EnvFactory; EnvFactory('rabbit', num_worlds=1)().reset(); "
            "bad = [m for m in ('tsl_rl.train', 'tsl_rl.ppo', 'tsl_rl.collect', 'tsl_rl.policy') if m in sys.modules]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
