"""The specification's actor-critic networks, as SB3 ``ActorCriticPolicy`` subclasses.

- :class:`TrustActorCriticPolicy`: separate actor and critic MLPs (default two 256-unit Tanh layers each), a
  linear mean head and a state-independent log-std initialised at 0 (SB3's ``log_std`` parameter). Used by
  PPO and TRPO.
- :class:`SharedActorCriticPolicy`: the specification's A2C network, one shared trunk (default two 256-unit
  ReLU layers) feeding an actor head and a critic head.

Both keep SB3's ``net_arch`` / ``activation_fn`` arguments, add in-model observation normalization
(``normalize_observations=True``) and return-based reward scaling (``normalize_rewards=True``) whose
statistics are buffers of the policy (saved in the zip), and replace SB3's distribution objects by closed-form
expressions on the hot paths (diagonal Gaussian, categorical); every other case goes through SB3's code.
"""

from __future__ import annotations

import functools
import operator
from collections.abc import Callable
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.distributions import CategoricalDistribution, DiagGaussianDistribution
from stable_baselines3.common.policies import ActorCriticPolicy, BaseModel
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, CombinedExtractor, FlattenExtractor
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

from sb3_trust.common.distributions import categorical_log_prob_entropy, gaussian_entropy, gaussian_log_prob
from sb3_trust.common.normalization import ObservationNormalizer, RewardScaler, RunningMeanStd

SPEC_ACTOR_CRITIC_ARCH: dict[str, list[int]] = {"pi": [256, 256], "vf": [256, 256]}
SPEC_SHARED_ARCH: list[int] = [256, 256]


@functools.cache
def fused_adam_available() -> bool:
    """Whether this torch has a fused Adam kernel for CPU tensors (torch >= 2.4)."""
    try:
        th.optim.Adam([nn.Parameter(th.zeros(1))], fused=True)
    except (RuntimeError, TypeError, ValueError):
        return False
    return True


class SharedMlpExtractor(nn.Module):
    """One MLP trunk whose output feeds both the actor head and the critic head.

    :param feature_dim: input size
    :param net_arch: sizes of the trunk's hidden layers
    :param activation_fn: activation after each hidden layer
    """

    def __init__(self, feature_dim: int, net_arch: list[int], activation_fn: type[nn.Module]) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        last = feature_dim
        for width in net_arch:
            layers += [nn.Linear(last, width), activation_fn()]
            last = width
        self.shared_net = nn.Sequential(*layers)
        self.latent_dim_pi = last
        self.latent_dim_vf = last

    def forward(self, features: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        latent = self.shared_net(features)
        return latent, latent

    def forward_actor(self, features: th.Tensor) -> th.Tensor:
        return self.shared_net(features)

    def forward_critic(self, features: th.Tensor) -> th.Tensor:
        return self.shared_net(features)


# activations the NumPy actor knows (in place, on float32 arrays)
def structure_key(module: nn.Module) -> list[Any]:
    """Every submodule and parameter of ``module``, and whether each parameter trains: compare two keys with
    :func:`same_structure`.

    The fast paths (the NumPy actor, the closed-form passes) are built from the modules they find and cached;
    a cache is valid while this key is unchanged. It changes when a layer is replaced (``policy.action_net =
    nn.Linear(...)``), a parameter is replaced or frozen (``requires_grad_(False)``), not when values change in
    place (optimizer steps, ``load_state_dict``). About 3 us for the specification's policy."""
    key: list[Any] = []
    stack: list[nn.Module | None] = [module]
    pop, push, add = stack.pop, stack.extend, key.append
    while stack:
        mod = pop()
        add(mod)
        if mod is None:  # a child registered as None
            continue
        for param in mod._parameters.values():
            add(param)
            add(param is not None and param.requires_grad)
        push(mod._modules.values())
    return key


def same_structure(key: list[Any], other: list[Any] | None) -> bool:
    """Whether two :func:`structure_key` results name the same objects (by identity: tensors' ``==`` is
    elementwise)."""
    return other is not None and len(key) == len(other) and all(map(operator.is_, key, other))


_NUMPY_ACTIVATIONS: dict[type[nn.Module], Callable[[np.ndarray], np.ndarray]] = {
    nn.Tanh: lambda x: np.tanh(x, out=x),
    nn.ReLU: lambda x: np.maximum(x, 0.0, out=x),
}


# (transposed weight, bias, in-place activation or None) of one layer of the NumPy actor
_NumpyLayer = tuple[np.ndarray, np.ndarray, Callable[[np.ndarray], np.ndarray] | None]


class NumpyGaussianActor:
    """The actor of a plain MLP Gaussian policy evaluated with NumPy, for single steps of rollout collection.

    A batch of a few observations through a 256-unit MLP is a few microseconds of arithmetic, which PyTorch's
    per-operation dispatch and module calls multiply several times over; NumPy's overhead is far lower. The
    weights are views of the policy's parameters (the optimizer updates them in place), so nothing is copied.
    The mean is the same as PyTorch's to float32 rounding (tested to 1e-5); noise comes from NumPy's global
    generator, which SB3's ``set_random_seed`` seeds, so seeded runs stay deterministic.
    """

    def __init__(self, policy: TrustActorCriticPolicy, trunk: nn.Sequential) -> None:
        self._viewed: list[th.Tensor] = []
        _view = self._view
        self.layers: list[_NumpyLayer] = []
        modules = list(trunk)
        for i, module in enumerate(modules):
            if isinstance(module, nn.Linear):
                following = modules[i + 1] if i + 1 < len(modules) else None
                activation = _NUMPY_ACTIVATIONS.get(type(following)) if following is not None else None
                self.layers.append((_view(module.weight).T, _view(module.bias), activation))
        head = policy.action_net
        assert isinstance(head, nn.Linear)  # checked by build()
        self.layers.append((_view(head.weight).T, _view(head.bias), None))
        self.log_std = _view(policy.log_std)
        normalizer = policy.obs_normalizer
        rms: RunningMeanStd | None = None if normalizer is None else normalizer.stats["obs"]  # type: ignore[assignment]
        self.obs_mean = None if rms is None else _view(rms._mean32)
        self.obs_inv_std = None if rms is None else _view(rms._inv_std32)
        self.clip = policy.clip_observations
        self._sources = [(t, t.data_ptr()) for t in self._viewed]

    def views_valid(self) -> bool:
        """True while every viewed tensor keeps the storage the views were taken from."""
        return all(tensor.data_ptr() == pointer for tensor, pointer in self._sources)

    def _view(self, tensor: th.Tensor) -> np.ndarray:
        """A NumPy view (no copy) of a CPU tensor's current values, remembered for :meth:`views_valid`."""
        self._viewed.append(tensor)
        return tensor.detach().numpy()

    @classmethod
    def build(cls, policy: TrustActorCriticPolicy) -> NumpyGaussianActor | None:
        """The NumPy actor for ``policy``, or None when its structure is not the plain one this covers."""
        trunk = policy.plain_gaussian_trunk()
        if trunk is None or policy.device.type != "cpu":
            return None
        return cls(policy, trunk)

    def mean(self, obs: np.ndarray, layers: list[_NumpyLayer] | None = None) -> np.ndarray:
        """The actor's mean for ``obs``, through ``layers`` (default: the views of the current parameters)."""
        x = np.asarray(obs, dtype=np.float32)
        if self.obs_mean is not None:
            x = np.clip((x - self.obs_mean) * self.obs_inv_std, -self.clip, self.clip)
        for weight_t, bias, activation in self.layers if layers is None else layers:
            x = x @ weight_t
            x += bias
            if activation is not None:
                x = activation(x)
        return x

    def rollout_sampler(self, n_steps: int, n_envs: int) -> RolloutSampler:
        """``sample`` for the ``n_steps`` steps of one rollout, and the log-probabilities of its actions."""
        return RolloutSampler(self, n_steps, n_envs)


# rollouts at least this long (steps per env) run the actor on C-order copies of its weights (RolloutSampler)
_COPY_WEIGHTS_MIN_STEPS = 128


class RolloutSampler:
    """Samples the actions of one rollout's steps; knows their log-probabilities before the first step.

    The parameters do not change during collection, so the weights are copied once (into the layout fastest for
    single observations; the same actions to float32 rounding), the noise of every step is drawn in one call,
    the standard deviation computed once, and each action's log-probability follows from its noise alone:
    ``a = mu + sigma * z`` has ``log p(a) = -|z|^2 / 2 - sum(log sigma) - d log(2 pi) / 2``. That saves the
    actor's share of the batched pass at the end of the rollout (only values are left to compute there). A
    callback that changes the policy's parameters during collection therefore acts from the next rollout.
    """

    def __init__(self, actor: NumpyGaussianActor, n_steps: int, n_envs: int) -> None:
        self.actor = actor
        dim = len(actor.log_std)
        noise = np.random.standard_normal((n_steps, n_envs, dim))  # noqa: NPY002  (see NumpyGaussianActor)
        log_std = actor.log_std.astype(np.float64)
        #: ``(n_steps, n_envs)`` log-probabilities of the actions this sampler returns, step by step
        self.log_probs = (-0.5 * np.square(noise).sum(axis=-1) - log_std.sum() - 0.5 * dim * np.log(2 * np.pi)).astype(
            np.float32
        )
        scaled_noise = (noise * np.exp(log_std)).astype(np.float32)
        # one environment: the steps run on 1-D rows, whose elementwise operations skip broadcasting (a third
        # less time for each bias addition); the action is returned as the (1, dim) row callers expect
        self._single = n_envs == 1
        self._scaled_noise = iter(scaled_noise[:, 0] if self._single else scaled_noise)
        # C-contiguous copies of the transposed weights: a one-observation product with them is faster than
        # with the transposed views (9.8 against 15.6 us per step for HalfCheetah-v5's actor, measured here),
        # but the copy costs about 70 us, which only long rollouts repay (not A2C's 5 steps)
        self._layers = actor.layers
        if n_steps >= _COPY_WEIGHTS_MIN_STEPS:
            self._layers = [(np.ascontiguousarray(w), bias, activation) for w, bias, activation in actor.layers]

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if self._single:
            action = self.actor.mean(obs.reshape(-1), self._layers)
            action += next(self._scaled_noise)
            return action[None]
        actions = self.actor.mean(obs, self._layers)
        actions += next(self._scaled_noise)
        return actions


class TrustActorCriticPolicy(ActorCriticPolicy):
    """The specification's actor-critic policy (PPO, TRPO).

    Takes every argument of SB3's ``ActorCriticPolicy``; the defaults that differ are ``net_arch``
    (``dict(pi=[256, 256], vf=[256, 256])``) and the two below.

    :param normalize_observations: normalize observations with running mean and variance kept in the policy's
        state (updated only from collected rollouts), clipped to ``[-clip_observations, clip_observations]``
    :param normalize_rewards: scale rewards by the running std of the discounted return (statistics kept in
        the policy's state)
    :param clip_observations: clip range of normalized observations
    """

    obs_normalizer: ObservationNormalizer | None
    reward_scaler: RewardScaler | None
    default_net_arch: Any = SPEC_ACTOR_CRITIC_ARCH
    default_activation_fn: type[nn.Module] = nn.Tanh

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Schedule,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        activation_fn: type[nn.Module] | None = None,
        *args: Any,
        normalize_observations: bool = False,
        normalize_rewards: bool = False,
        clip_observations: float = 10.0,
        **kwargs: Any,
    ) -> None:
        if net_arch is None:
            net_arch = self.default_net_arch.copy()
        optimizer_class = kwargs.get("optimizer_class", th.optim.Adam)
        if kwargs.get("optimizer_kwargs") is None and optimizer_class is th.optim.Adam:
            # SB3's default eps, and the fused Adam kernel: one kernel instead of a Python loop over
            # parameters (0.24 ms instead of 0.84 ms per step for the spec's network, measured here)
            kwargs["optimizer_kwargs"] = {"eps": 1e-5, **({"fused": True} if fused_adam_available() else {})}
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch,
            activation_fn or self.default_activation_fn,
            *args,
            **kwargs,
        )
        self.normalize_observations = normalize_observations
        self.normalize_rewards = normalize_rewards
        self.clip_observations = clip_observations
        self.obs_normalizer = (
            ObservationNormalizer(observation_space, clip_observations) if normalize_observations else None
        )
        self.reward_scaler = RewardScaler() if normalize_rewards else None
        # exact type checks: subclasses of these (SAC's squashed Gaussian) have other formulas
        self._is_gaussian = type(self.action_dist) is DiagGaussianDistribution
        self._is_categorical = type(self.action_dist) is CategoricalDistribution

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            normalize_observations=self.normalize_observations,
            normalize_rewards=self.normalize_rewards,
            clip_observations=self.clip_observations,
        )
        return data

    def set_training_mode(self, mode: bool) -> None:
        # SB3 switches modes twice per update (collection, training) and predict() sets one every call; walking
        # every submodule costs ~0.4 ms per switch, a quarter of an A2C update. Skip the walk when the mode is
        # already set and no module was added or replaced.
        # Switching walks every submodule through nn.Module.train's recursion; the module list is collected
        # once (again when a module is replaced: structure_key) and the flags set directly (same result as
        # train(mode)), in each module's __dict__, where nn.Module keeps ``training`` (its __setattr__ costs
        # ~5 us a call)
        key = structure_key(self)  # a module added since the last switch must be switched too
        cached: tuple[list[Any], list[nn.Module]] | None = self.__dict__.get("_all_modules")
        changed = cached is None or not same_structure(key, cached[0])
        if cached is None or changed:
            cached = self.__dict__["_all_modules"] = (key, list(self.modules()))
        if self.training != mode or changed:
            for module in cached[1]:
                if type(module).__setattr__ is nn.Module.__setattr__:
                    module.__dict__["training"] = mode
                else:  # a module with its own __setattr__ (a TorchScript module keeps the flag in C++)
                    module.training = mode

    # --- normalization ----------------------------------------------------------------------------------

    def normalize_obs(self, obs: PyTorchObs) -> PyTorchObs:
        return obs if self.obs_normalizer is None else self.obs_normalizer(obs)

    def update_normalization(self, observations: np.ndarray | dict[str, np.ndarray]) -> None:
        """Merge freshly collected observations into the running statistics (a no-op when off)."""
        if self.obs_normalizer is not None:
            self.obs_normalizer.update(observations)

    # --- features -----------------------------------------------------------------------------------------

    def extract_features(  # type: ignore[override]
        self, obs: PyTorchObs, features_extractor: BaseFeaturesExtractor | None = None
    ) -> th.Tensor | tuple[th.Tensor, th.Tensor]:
        return super().extract_features(self.normalize_obs(obs), features_extractor)

    def _latents(self, obs: PyTorchObs) -> tuple[th.Tensor, th.Tensor]:
        features = self.extract_features(obs)
        if self.share_features_extractor:
            return self.mlp_extractor(features)
        pi_features, vf_features = features
        return self.mlp_extractor.forward_actor(pi_features), self.mlp_extractor.forward_critic(vf_features)

    def _latent_pi(self, obs: PyTorchObs) -> th.Tensor:
        features = BaseModel.extract_features(self, self.normalize_obs(obs), self.pi_features_extractor)
        return self.mlp_extractor.forward_actor(features)

    # --- SB3 interface, with closed forms where they apply ------------------------------------------------

    def forward(self, obs: th.Tensor, deterministic: bool = False) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        if not self._is_gaussian:
            return super().forward(obs, deterministic)
        latent_pi, latent_vf = self._latents(obs)
        mean = self.action_net(latent_pi)
        actions = mean if deterministic else mean + th.randn_like(mean) * self.log_std.exp()
        return actions, self.value_net(latent_vf), gaussian_log_prob(actions, mean, self.log_std)

    def plain_gaussian_trunk(self) -> nn.Sequential | None:
        """The actor's MLP trunk when the actor is the plain structure that fast paths cover: flat Box
        observations (no features-extractor parameters), a ``Sequential`` of ``Linear`` and Tanh/ReLU layers,
        a linear mean head and a state-independent log-std (no gSDE). None otherwise."""
        if not self._is_gaussian or self.use_sde or not isinstance(self.action_net, nn.Linear):
            return None
        if not isinstance(self.pi_features_extractor, FlattenExtractor) or len(self.observation_space.shape) != 1:  # type: ignore[arg-type]
            return None
        extractor = self.mlp_extractor
        trunk = getattr(extractor, "shared_net" if isinstance(extractor, SharedMlpExtractor) else "policy_net", None)
        if not isinstance(trunk, nn.Sequential):
            return None
        if any(not isinstance(m, nn.Linear) and type(m) not in _NUMPY_ACTIVATIONS for m in trunk):
            return None
        return trunk

    def numpy_actor(self) -> NumpyGaussianActor | None:
        """A NumPy evaluation of the actor for rollout steps, when the policy has the plain structure.

        Cached: the actor holds views of the parameters, valid as long as each parameter keeps its storage
        (optimizers and ``load_state_dict`` write in place) and the modules are the same (:func:`structure_key`);
        a parameter given new storage, or a module replaced, rebuilds it."""
        key = structure_key(self)
        cached = self.__dict__.get("_numpy_actor")
        if cached is not None and same_structure(key, cached[0]) and (cached[1] is None or cached[1].views_valid()):
            return cached[1]
        actor = NumpyGaussianActor.build(self)
        self.__dict__["_numpy_actor"] = (key, actor)
        return actor

    def sample_actions(self, obs: PyTorchObs) -> th.Tensor:
        """Stochastic actions from the actor alone (no critic pass), as used during rollout collection."""
        latent_pi = self._latent_pi(obs)
        if self._is_gaussian:
            mean = self.action_net(latent_pi)
            return mean + th.randn_like(mean) * self.log_std.exp()
        actions = self._get_action_dist_from_latent(latent_pi).get_actions(deterministic=False)
        return actions.reshape((-1, *self.action_space.shape))  # type: ignore[misc]

    def evaluate_actions(self, obs: PyTorchObs, actions: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor | None]:
        if not (self._is_gaussian or self._is_categorical):
            return super().evaluate_actions(obs, actions)
        latent_pi, latent_vf = self._latents(obs)
        values = self.value_net(latent_vf)
        if self._is_gaussian:
            mean = self.action_net(latent_pi)
            return values, gaussian_log_prob(actions, mean, self.log_std), gaussian_entropy(self.log_std, len(mean))
        log_prob, entropy = categorical_log_prob_entropy(self.action_net(latent_pi), actions)
        return values, log_prob, entropy

    def get_distribution(self, obs: PyTorchObs):
        return self._get_action_dist_from_latent(self._latent_pi(obs))

    def predict_values(self, obs: PyTorchObs) -> th.Tensor:
        features = BaseModel.extract_features(self, self.normalize_obs(obs), self.vf_features_extractor)
        return self.value_net(self.mlp_extractor.forward_critic(features))


class MultiInputTrustActorCriticPolicy(TrustActorCriticPolicy):
    """:class:`TrustActorCriticPolicy` for ``Dict`` observations (goal-conditioned robot environments):
    the entries are flattened and concatenated by SB3's ``CombinedExtractor``."""

    def __init__(
        self, *args: Any, features_extractor_class: type[BaseFeaturesExtractor] = CombinedExtractor, **kwargs: Any
    ):
        super().__init__(*args, features_extractor_class=features_extractor_class, **kwargs)


class SharedActorCriticPolicy(TrustActorCriticPolicy):
    """The specification's A2C network: a shared MLP trunk (default two 256-unit ReLU layers), a linear actor
    head and a linear critic head.

    ``net_arch`` as a list gives the trunk's layer sizes; as ``dict(pi=[...], vf=[...])`` it builds SB3's
    separate networks instead (useful to compare with SB3's A2C at an identical network).
    """

    default_net_arch: Any = SPEC_SHARED_ARCH
    default_activation_fn: type[nn.Module] = nn.ReLU

    def _build_mlp_extractor(self) -> None:
        if isinstance(self.net_arch, dict):
            super()._build_mlp_extractor()
            return
        self.mlp_extractor = SharedMlpExtractor(  # type: ignore[assignment]
            self.features_dim, list(self.net_arch), self.activation_fn
        )


class MultiInputSharedActorCriticPolicy(SharedActorCriticPolicy):
    """:class:`SharedActorCriticPolicy` for ``Dict`` observations."""

    def __init__(
        self, *args: Any, features_extractor_class: type[BaseFeaturesExtractor] = CombinedExtractor, **kwargs: Any
    ):
        super().__init__(*args, features_extractor_class=features_extractor_class, **kwargs)


__all__ = [
    "MultiInputSharedActorCriticPolicy",
    "MultiInputTrustActorCriticPolicy",
    "SharedActorCriticPolicy",
    "SharedMlpExtractor",
    "TrustActorCriticPolicy",
]
