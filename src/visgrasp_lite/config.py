"""Every size the project uses, per profile, in one place.

The profile is chosen by the environment variable ``VISGRASP_PROFILE`` (``smoke``, ``fast`` or
``full``; default ``fast``) or passed explicitly.  Chapters and CLI commands read sizes only
from :func:`get_config`; the code path is the same in all three profiles, only sizes change.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from typing import Any

PROFILES = ("smoke", "fast", "full")
DEFAULT_PROFILE = "fast"
PROFILE_ENV = "VISGRASP_PROFILE"
SEED_ENV = "VISGRASP_SEED"


@dataclass(frozen=True)
class TurntableConfig:
    """Sizes of the synthetic turntable library (chapter 3's ALOI / COIL-100 stand-in)."""

    objects_per_family: int
    n_views: int  # evenly spaced around 360 degrees; 72 = every 5 degrees as in ALOI and COIL
    image_size: int  # square render, pixels
    camera_distance_cm: float = 124.5  # ALOI: camera 124.5 cm from the turntable axis
    camera_height_cm: float = 30.0  # ALOI: camera 30 cm above the turntable
    fov_deg: float = 15.0  # vertical field of view: about 33 cm of scene at the object


@dataclass(frozen=True)
class WebcamConfig:
    """Sizes of the webcam variants (the real-time chapter's test frames)."""

    objects_per_family: int
    views_per_object: int
    width: int
    height: int


@dataclass(frozen=True)
class SceneConfig:
    """Sizes of the Cornell-like grasp scenes (chapters 4 and 5)."""

    objects_per_family: int
    views_per_object: int  # Cornell has 2 to 8 views per object
    width: int
    height: int


@dataclass(frozen=True)
class CNNConfig:
    """Cross-validation and training sizes for the small CNN (thesis 3.3 to 3.5)."""

    folds: int
    inits: int
    epochs: int
    table33_folds: int = 2  # the Table 3.3 variants other than the two main networks
    table33_epochs: int = 10
    real_view_step: int = 1  # on real turntable sets keep every n-th view (smoke: fewer images)
    batch_size: int = 64
    lr: float = 0.05
    momentum: float = 0.9
    weight_decay: float = 5e-4
    schedule: str = "cosine"  # learning rate over the epochs: "cosine" (annealed to 0) or "constant"
    filters: int = 5  # first-layer filters (3.4.1: five 5 x 5 filters)
    coil100_one_layer_filters: int = 15  # the COIL-100 one-layer network of Fig 3.4 has 15


@dataclass(frozen=True)
class ClassicalConfig:
    """Hand-made feature baselines (thesis 2.3): dense SIFT bag of visual words and HOG, linear SVMs."""

    n_words: int  # k-means codebook size
    sift_step: int = 8  # dense SIFT grid step, px (on 128 x 128 images)
    sift_size: float = 12.0  # keypoint diameter, px
    max_descriptors: int = 20000  # descriptors sampled to fit the codebook
    svm_c: float = 1.0


@dataclass(frozen=True)
class TransferConfig:
    """Transfer learning (thesis 3.6): EfficientNet-Lite0 (ImageNet) probe and fine-tune, ResNet-18 from scratch."""

    image_size: int  # network input, px (the thesis: 224)
    finetune_folds: int  # BOC folds that fine-tune / train from scratch (the probe uses all)
    finetune_epochs: int
    view_step: int = 1  # keep every n-th view for fine-tuning and scratch training
    batch_size: int = 32
    lr: float = 0.003
    momentum: float = 0.9
    weight_decay: float = 1e-4
    scratch_lr: float = 0.05  # ResNet-18 from random weights, this book's control
    scratch_weight_decay: float = 5e-4
    scratch_scale: float = 0.5  # the ResNet-18 sees image_size * scratch_scale pixels (at least 32)
    probe_c: float = 0.5  # inverse L2 strength of the linear probe's logistic regression
    finetune_woc: bool = True  # also fine-tune / train from scratch on within-object folds


@dataclass(frozen=True)
class FCRNConfig:
    """Grasp belief maps and the multi-hypothesis FCRN (thesis chapter 4)."""

    input_size: int  # crop resized to this (the thesis: 256); maps are half of it
    epochs: int
    folds: int  # folds evaluated (the thesis: 5 image- / object-wise, 2 between-shape)
    hypotheses: tuple[int, ...] = (1, 5)
    batch_size: int = 8  # for M > 1 (and for M = 1 unless batch_size_single is set)
    lr: float = 1e-3
    augment: bool = True  # 4.4.2's rotation, translation and scale
    encoder: str = "lite0"
    skips: bool = False  # long skip connections from the encoder (the thesis's ablation 4.5.4)
    freeze_encoder: bool = False  # train the decoder only (keeps the ImageNet encoder as it is)
    fg_weight: float = 0.0  # per-pixel L2 weight 1 + fg_weight * target; 0 is Eq 4.2's plain L2
    decoder_width: int = 256  # channels after the bottleneck, halved by each up-projection
    optimizer: str = "adam"  # "adam" or "sgd" (with momentum 0.9)
    weight_decay: float = 0.0
    dropout: float = 0.0  # dropout before the output layer
    schedule: str = "constant"  # learning rate: "constant", "cosine" (per epoch) or "onecycle" (per step)
    workers: int = 0  # processes that train folds side by side; 0: $VISGRASP_JOBS or one per core
    batch_size_single: int = 0  # batch size of the M = 1 network; 0: batch_size (4.4.2: 20 for M = 1, 5 for M > 1)
    dihedral: int = 1  # with a frozen encoder and no augmentation, features are computed once for each
    #                    crop in 1 (as is), 2 (and mirrored), 4 (and turned upside down) or 8 views
    copies: int = 0  # with a frozen encoder and no augmentation: this many 4.4.2-augmented copies of every
    #                  crop, drawn once and their features cached, as extra views (the thesis drew 6 once)
    min_image_steps: int = 0  # the fcrn experiment's fold networks (each FCRN and GG-CNN) see at least this many
    #                           training crops in all: epochs = max(epochs, ceil(min_image_steps / crops)), so a
    #                           small set gets the optimiser steps a large one gets (0: the epochs as they are)
    small_set_views: int = 1  # dihedral views (1 to 8) of every crop read in a run whose folds min_image_steps gives
    #                           more epochs (a small set), features cached once, as fcrn.dihedral's
    only_clear_maps: bool = False  # True: a map decodes only when clear, its weaker plate at 35 % of the stronger
    #                                (this book's earlier reading); False: at 10 %, the clear maps ranked first
    real_folds: int = 0  # folds evaluated on a real dataset (the Cornell subset; 0: ``folds``): its 75 images make
    #                      15-image folds, whose top accuracies swing by 20 points or more from fold to fold
    timing_images: int = 10  # test crops each network of Table 4.1 (every FCRN, GG-CNN) is timed on one at a
    #                          time (its ms per image); Table 5.2 times each fusion design on one test crop


@dataclass(frozen=True)
class FusionConfig:
    """Thesis chapter 5: the multi-task FCRN (5.2.1) and the grip classifiers A1 to A6 (5.2.2).
    The FCRN itself is the ``fcrn`` section's recipe with M = ``hypotheses``, the grasp
    term's foreground weight ``grasp_fg_weight`` and ``fcrn_epochs`` epochs."""

    input_size: int  # classifier input, px (the thesis: 224; maps 112 resized to it)
    epochs: int  # classifier training epochs (the thesis: 40)
    folds: int  # WOC (image-wise) and BOC (object-wise, stratified by grip) folds evaluated
    hypotheses: int = 5
    depth_weight: float = 0.5  # loss = 1 x grasp (Eq 4.4) + depth_weight x depth (Eq 4.2), 5.2.1
    grip_weight: float = 10.0  # A2's third task: + grip_weight x cross-entropy (the thesis: not stated)
    grasp_fg_weight: float = 0.0  # the grasp term's foreground weight in this chapter's FCRNs (0: Eq 4.2's plain L2)
    fcrn_epochs: int = 0  # epochs of this chapter's FCRNs (multi-task and single-task); 0: the fcrn section's
    class_from: str = "encoder"  # A2's grip head pools "encoder" features (the thesis) or the first "decoder" layer
    freeze_backbone: bool = False  # classifiers: train only new layers (first convolution, head, voter)
    optimizer: str = "sgd"
    lr: float = 1e-5
    momentum: float = 0.9
    weight_decay: float = 1e-3
    dropout: float = 0.8  # before each classifier's last layer (the thesis's 0.8; read as the drop rate)
    batch_size: int = 10
    blend_weight: float = 0.5  # A4: w G(m) + (1 - w) I, Eq 5.1
    voter_hidden: int = 16  # A5 / A6: hidden units of the one-hidden-layer voter
    voter_folds: int = 2  # A5 / A6: the voter learns from out-of-fold scores of inner folds of the training set
    folds_total: int = 5  # WOC / BOC folds drawn (the first ``folds`` are evaluated)


@dataclass(frozen=True)
class RealtimeConfig:
    """The real-time network's training (thesis 3.4.6): the turntable library plus ``copies``
    domain-randomised frames of every image (``augmentations``, see
    :mod:`visgrasp_lite.realtime.augment`); ``grips`` is 4 (the thesis) or 5 (with lateral)."""

    augmentations: tuple[str, ...] = ("background", "clutter", "lighting", "blur", "noise", "jitter")
    copies: int = 3
    epochs: int = 0  # 0: the cnn section's epochs
    grips: int = 4
    class_weights: bool = True  # the loss weighted by inverse grip frequency in the training set (beyond the thesis,
    #                             which balanced its classes by photographing 71 more objects, 3.4.1): the book's
    #                             targets ask every grip, not only the mean, to be right at least half the time
    ablation_copies: int = 1  # randomised frames per image in the ablation's networks (one per variant)
    ablation_view_step: int = 1  # the ablation's networks see every n-th turntable image
    seeds: int = 1  # networks trained (initialisation and shuffling seeds seed, seed + 1, ...) for the spread
    photo_reference_sizes: tuple[int, ...] = (96, 224)  # crop sizes (px) of the in-domain reference on photos
    #                                                     (realtime.photos.in_domain_reference)
    photo_library_step: int = 4  # the library reference on photos learns from every n-th image of the real
    #                              library (realtime.photos.library_reference)
    finetune_size: int = 128  # the ImageNet backbone fine-tuned on the real library (realtime.photos.finetuned_reference,
    #                           the realtime-finetune experiment, beyond the thesis): its crop size (px), epochs, peak
    finetune_epochs: int = 8  # learning rate (one-cycle, Adam) and every n-th library image trained on. Set from a
    finetune_lr: float = 3e-4  # probe scored on the same Cornell photos, which trained the new head at ten times the
    finetune_step: int = 2  # trunk's rate (128 px, 6 and 8 epochs, 1e-4 and 3e-4; 224 px, 5 epochs): 35 to 48 %
    #                         after the last epoch, every one below the majority class
    real_view_step: int = 1  # trained on a real turntable set (COIL-100, ALOI): every n-th 5-degree view
    refine_iters: int = 2  # GrabCut rounds refining the snapshot's mask in the system's test pipeline (0: none);
    #                        the training frames keep the edge pipeline's masks (realtime.system.system_pipeline)
    depth_rescale: bool = True  # the system's pipeline sizes each snapshot by the object's distance read from the
    #                             webcam's depth channel (beyond the thesis: its 5.4.2 proposes it)
    depth_segment_m: float = 0.02  # the system's pipeline reads the object's mask from the depth channel: the pixels
    #                                nearer than the table's plane by over this (m; 0: never; beyond the thesis).
    #                                2 cm is about six standard deviations of a 5 x 5 median of readings at 1.25 m;
    #                                tried on the fast test against 3 and 4 cm (realtime.snapshot.depth_mask)
    jitter_scale: tuple[float, float] = (0.92, 1.08)  # the randomised frames' apparent size (log-uniform range):
    #                                                   with depth_rescale, what is left of the distance is the depth
    #                                                   reading's error (the sensor's +-3 % calibration and the object's
    #                                                   own depth), with a margin; without it, the distance's own range,
    #                                                   (0.6, 1.6)


@dataclass(frozen=True)
class Config:
    """All sizes of one profile plus the seed.  Build it with :func:`get_config`."""

    profile: str
    seed: int
    turntable: TurntableConfig
    webcam: WebcamConfig
    scenes: SceneConfig
    cnn: CNNConfig
    classical: ClassicalConfig
    transfer: TransferConfig
    fcrn: FCRNConfig
    fusion: FusionConfig
    realtime: RealtimeConfig = field(default_factory=RealtimeConfig)
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready copy, stored in every results record."""
        return dataclasses.asdict(self)

    def with_seed(self, seed: int) -> "Config":
        """The same sizes with another seed."""
        return dataclasses.replace(self, seed=int(seed))

    def fusion_fcrn_epochs(self) -> int:
        """The epochs of the fusion chapter's FCRNs (multi-task and single-task):
        ``fusion.fcrn_epochs`` where set, else the ``fcrn`` section's."""
        return self.fusion.fcrn_epochs or self.fcrn.epochs


# The FCRN recipe of the CPU profiles; the FCRN chapter's fcrn-recipe experiment measures what
# the skips, the schedule, the epochs, the foreground weight and the thesis's augmented copies
# buy (at M = 1, and at the largest M in the rows about the loss, the epochs and the copies).
# The loss is Eq 4.2's plain L2 and fast trains 16 epochs: this book's earlier recipe (a
# foreground weight of 20, 7 epochs) held M = 5 below M = 1, which that table shows; 12 epochs
# (the recipe until stop 51) gave image-wise M = 1 73.6 %, M = 5 75.9 %, any-right 90.7 %, and 16
# gave 78.2, 83.8 and 90.7 % (fast, seed 0, 2 folds, this AMD EPYC; benchmarks/TIMINGS.md).
_CPU_FCRN: dict[str, Any] = dict(skips=True, freeze_encoder=True, decoder_width=128, augment=False,
                                 lr=2e-3, schedule="onecycle")

# The classifier recipe of the CPU profiles: the pretrained backbone frozen (only new layers learn),
# Adam at a rate a linear head learns at in a few epochs, A2's grip head on a layer that trains;
# the grasp term of this chapter's FCRNs weighted on the plates: with Eq 4.2's plain L2 the depth
# term drowned the sparse grasp maps in the narrow shared decoder (the multitask experiment, fast:
# multi-task grasp 0.0 % WOC at depth weight 0.5, 1.1 % at 0.05).
_CPU_FUSION: dict[str, Any] = dict(freeze_backbone=True, optimizer="adam", lr=3e-3, weight_decay=1e-4, dropout=0.5,
                                   batch_size=16, class_from="decoder", grasp_fg_weight=20.0)

_SIZES: dict[str, dict[str, Any]] = {
    "smoke": dict(
        turntable=TurntableConfig(objects_per_family=3, n_views=8, image_size=64),
        webcam=WebcamConfig(objects_per_family=2, views_per_object=2, width=160, height=120),
        scenes=SceneConfig(objects_per_family=2, views_per_object=2, width=160, height=120),
        cnn=CNNConfig(folds=2, inits=2, epochs=2, table33_folds=1, table33_epochs=1, real_view_step=6),
        classical=ClassicalConfig(n_words=32, sift_step=16, max_descriptors=4000),
        transfer=TransferConfig(image_size=64, finetune_folds=1, finetune_epochs=1, view_step=2),
        fcrn=FCRNConfig(input_size=64, epochs=1, folds=2, hypotheses=(1, 3), batch_size=8, workers=1,
                        timing_images=2, real_folds=2, **_CPU_FCRN),
        fusion=FusionConfig(input_size=32, epochs=1, folds=1, fcrn_epochs=1, **_CPU_FUSION),
        realtime=RealtimeConfig(copies=1, ablation_copies=1, ablation_view_step=3, real_view_step=12,
                                photo_reference_sizes=(96,), finetune_size=64, finetune_epochs=1, finetune_step=4),
    ),
    "fast": dict(
        turntable=TurntableConfig(objects_per_family=8, n_views=24, image_size=128),
        webcam=WebcamConfig(objects_per_family=2, views_per_object=7, width=320, height=240),
        scenes=SceneConfig(objects_per_family=12, views_per_object=3, width=320, height=240),
        cnn=CNNConfig(folds=3, inits=2, epochs=6, table33_folds=1, table33_epochs=4),
        classical=ClassicalConfig(n_words=200, sift_step=12),
        transfer=TransferConfig(image_size=96, finetune_folds=1, finetune_epochs=3, view_step=4, batch_size=16,
                                finetune_woc=False),
        fcrn=FCRNConfig(input_size=96, epochs=16, folds=2, min_image_steps=16 * 432, small_set_views=8, real_folds=5,
                        **_CPU_FCRN),  # the scenes' 16 epochs of 432 training crops: the Cornell subset's 60 crops
        #                                a fold get 116 epochs, the same steps, each crop in its 8 dihedral views
        fusion=FusionConfig(input_size=64, epochs=6, folds=2, fcrn_epochs=12, **_CPU_FUSION),  # 12: the epochs the
        #                                fusion chapter was sized and measured with (the fcrn section had 12 then)
        realtime=RealtimeConfig(copies=3, epochs=10, ablation_copies=1, ablation_view_step=3, seeds=2,
                                real_view_step=2),
    ),
    "full": dict(
        turntable=TurntableConfig(objects_per_family=36, n_views=72, image_size=128),
        webcam=WebcamConfig(objects_per_family=4, views_per_object=7, width=640, height=480),
        scenes=SceneConfig(objects_per_family=17, views_per_object=4, width=640, height=480),
        cnn=CNNConfig(folds=10, inits=10, epochs=30, table33_folds=10, table33_epochs=30),
        classical=ClassicalConfig(n_words=500, max_descriptors=100000),
        transfer=TransferConfig(image_size=224, finetune_folds=10, finetune_epochs=30, batch_size=50),
        fcrn=FCRNConfig(input_size=256, epochs=50, folds=5, real_folds=5, hypotheses=(1, 5, 10), batch_size=5,
                        batch_size_single=20,
                        weight_decay=5e-4,
                        dropout=0.5),
        fusion=FusionConfig(input_size=224, epochs=40, folds=5, fcrn_epochs=60),
        realtime=RealtimeConfig(copies=3, ablation_copies=3, seeds=5, finetune_size=224, finetune_step=1),
    ),
}


# ----------------------------------------------------------------------------- the thesis's settings

NOT_STATED = "not stated"


@dataclass(frozen=True)
class ThesisSetting:
    """The thesis's value of one setting, where it says so (``NOT_STATED`` where it is silent)."""

    value: Any
    section: str
    note: str = ""


# Keyed by the setting's dotted path in Config.to_dict().  Chapter 3: 3.3 (COIL-100), 3.4 (ALOI
# and the Newcastle library), 3.6 (transfer); chapter 4: 4.4.2.
THESIS_SETTINGS: dict[str, ThesisSetting] = {
    "turntable.n_views": ThesisSetting(72, "3.3, 3.4", "ALOI and COIL-100: every 5 degrees"),
    "turntable.objects_per_family": ThesisSetting(NOT_STATED, "Table 3.1",
                                                  "544 real objects (ALOI 473 + Newcastle 71), not families"),
    "cnn.folds": ThesisSetting(10, "3.3.3"),
    "cnn.inits": ThesisSetting(10, "3.3.3"),
    "cnn.epochs": ThesisSetting(NOT_STATED, "3.4.3"),
    "cnn.table33_folds": ThesisSetting(10, "3.3.4", "every Table 3.3 variant: 10 folds x 10 initialisations"),
    "cnn.table33_epochs": ThesisSetting(NOT_STATED, "3.3.4"),
    "cnn.real_view_step": ThesisSetting(1, "3.3", "every view of COIL-100"),
    "cnn.batch_size": ThesisSetting(NOT_STATED, "3.4.3", "mini-batch momentum gradient descent"),
    "cnn.lr": ThesisSetting(NOT_STATED, "3.4.3"),
    "cnn.momentum": ThesisSetting(NOT_STATED, "3.4.3"),
    "cnn.weight_decay": ThesisSetting(NOT_STATED, "3.4.3", "a Tikhonov term, weight not given"),
    "cnn.schedule": ThesisSetting(NOT_STATED, "3.4.3"),
    "cnn.filters": ThesisSetting(5, "3.4.1"),
    "cnn.coil100_one_layer_filters": ThesisSetting(15, "Fig 3.4"),
    "transfer.image_size": ThesisSetting(224, "Table 3.8"),
    "transfer.finetune_epochs": ThesisSetting(30, "3.6.2"),
    "transfer.finetune_folds": ThesisSetting(1, "3.6.2", "one test set of seen and unseen objects"),
    "transfer.batch_size": ThesisSetting(50, "Table 3.8"),
    "transfer.lr": ThesisSetting(0.2, "Table 3.8"),
    "transfer.momentum": ThesisSetting(0.9, "Table 3.8"),
    "transfer.weight_decay": ThesisSetting(NOT_STATED, "Table 3.8"),
    "transfer.view_step": ThesisSetting(1, "3.6.1", "every training view"),
    "webcam.width": ThesisSetting(640, "3.4.6"),
    "webcam.height": ThesisSetting(480, "3.4.6"),
    "webcam.views_per_object": ThesisSetting(7, "3.5.2"),
    "realtime.augmentations": ThesisSetting("none", "3.4.6", "trained on ALOI photographs, whose variety a webcam "
                                            "frame falls inside"),
    "realtime.copies": ThesisSetting(0, "3.4.6", "no randomised frames"),
    "realtime.epochs": ThesisSetting(NOT_STATED, "3.4.3"),
    "realtime.grips": ThesisSetting(4, "3.4", "lateral is future work, 3.7.5"),
    "realtime.seeds": ThesisSetting(1, "3.5.2", "one network"),
    "realtime.real_view_step": ThesisSetting(1, "3.4.1", "every ALOI view"),
    "realtime.refine_iters": ThesisSetting(0, "3.4.6, Fig 3.11", "the thesis's pipeline ends at erosion and noise "
                                                                 "filtering; no colour refinement of the mask"),
    "realtime.depth_rescale": ThesisSetting(False, "3.4.6, 5.4.2", "an RGB webcam; 5.4.2 proposes rescaling the image "
                                                                  "by the depth-measured distance"),
    "realtime.depth_segment_m": ThesisSetting(0.0, "3.4.6, Fig 3.11", "an RGB webcam: the mask from edges only"),
    "realtime.jitter_scale": ThesisSetting("none", "3.4.6", "no randomised frames"),
    "realtime.class_weights": ThesisSetting(False, "3.4.1, Eq A.17", "plain cross-entropy; the classes balanced "
                                                                    "by photographing 71 more objects"),
    "realtime.ablation_copies": ThesisSetting(NOT_STATED, "-", "no ablation in the thesis"),
    "realtime.ablation_view_step": ThesisSetting(NOT_STATED, "-", "no ablation in the thesis"),
    "scenes.width": ThesisSetting(640, "4.4.1", "Cornell"),
    "scenes.height": ThesisSetting(480, "4.4.1", "Cornell"),
    "fcrn.input_size": ThesisSetting(256, "4.4.2", "350-px crop resized to 256, maps 128"),
    "fcrn.epochs": ThesisSetting(50, "4.4.2"),
    "fcrn.min_image_steps": ThesisSetting(0, "4.4.2", "50 epochs of every set"),
    "fcrn.small_set_views": ThesisSetting(1, "4.4.2", "4.4.2's augmentation for every set, no dihedral views"),
    "fcrn.folds": ThesisSetting(5, "4.4.3", "5 image- and object-wise folds, 2 between-shape"),
    "fcrn.real_folds": ThesisSetting(5, "4.4.3", "Cornell's 5 image- and object-wise folds"),
    "fcrn.hypotheses": ThesisSetting((1, 5, 10), "Table 4.1"),
    "fcrn.batch_size": ThesisSetting(5, "4.4.2", "for M > 1"),
    "fcrn.batch_size_single": ThesisSetting(20, "4.4.2", "for M = 1"),
    "fcrn.lr": ThesisSetting(5e-4, "4.4.2"),
    "fcrn.optimizer": ThesisSetting("sgd", "4.4.2", "momentum 0.9"),
    "fcrn.weight_decay": ThesisSetting(5e-4, "4.4.2"),
    "fcrn.dropout": ThesisSetting(0.5, "4.4.2"),
    "fcrn.augment": ThesisSetting(True, "4.4.2"),
    "fcrn.encoder": ThesisSetting("resnet50", "4.3.2", "ImageNet-pretrained"),
    "fcrn.skips": ThesisSetting(False, "4.5.4", "skips are the ablation, 3 % worse"),
    "fcrn.freeze_encoder": ThesisSetting(False, "4.4.2", "all layers trained"),
    "fcrn.fg_weight": ThesisSetting(0.0, "Eq 4.2", "plain L2"),
    "fcrn.only_clear_maps": ThesisSetting(NOT_STATED, "4.4.4", "a deformed map yields no rectangle; how deformed "
                                                              "is not said"),
    "fusion.hypotheses": ThesisSetting(5, "5.2.1", "five grasp maps"),
    "fusion.depth_weight": ThesisSetting(0.5, "5.3.4", "loss = 1 x grasp + 0.5 x depth"),
    "fusion.blend_weight": ThesisSetting(0.5, "5.3.5", "A4's w in Eq 5.1"),
    "fusion.momentum": ThesisSetting(0.9, "5.3.5"),
    "fusion.input_size": ThesisSetting(224, "5.3.5", "RGB 224, maps and depth 112 resized to 224"),
    "fusion.epochs": ThesisSetting(40, "5.3.5"),
    "fusion.fcrn_epochs": ThesisSetting(60, "5.3.4", "the multi-task FCRN: 60 rather than chapter 4's 50"),
    "fusion.folds": ThesisSetting(NOT_STATED, "5.3.2", "\"the same splits\" as chapter 3; their number is not given"),
    "fusion.folds_total": ThesisSetting(NOT_STATED, "5.3.2"),
    "fusion.grip_weight": ThesisSetting(NOT_STATED, "5.2.2", "A2's three-task loss weights are not given"),
    "fusion.class_from": ThesisSetting("encoder", "5.2.2", "A2 pools the encoder's 2048-d features"),
    "fusion.freeze_backbone": ThesisSetting(False, "Table 5.2", "every design trained end to end, FCRN frozen"),
    "fusion.optimizer": ThesisSetting("sgd", "5.3.5", "momentum 0.9"),
    "fusion.lr": ThesisSetting(1e-5, "5.3.5"),
    "fusion.weight_decay": ThesisSetting(1e-3, "5.3.5"),
    "fusion.dropout": ThesisSetting(0.8, "5.3.5", "0.8: a drop rate or a keep probability, not said"),
    "fusion.batch_size": ThesisSetting(10, "5.3.5"),
    "fusion.grasp_fg_weight": ThesisSetting(0.0, "5.2.1", "Eq 4.4 on Eq 4.2's plain L2"),
    "fusion.voter_hidden": ThesisSetting(NOT_STATED, "5.2.2", "A5 / A6 voter architecture not given"),
    "fusion.voter_folds": ThesisSetting(NOT_STATED, "5.2.2", "what the voter is trained on is not said"),
    "fcrn.decoder_width": ThesisSetting(NOT_STATED, "4.3.2", "not given; Laina et al.'s decoder, which the FCRN "
                                                             "follows, has 1024 after ResNet-50's 2048 channels"),
}

# Differences that no setting of the config can undo (the same in every profile): the config
# sections they concern, the setting, the thesis's choice, this book's, and where and why.
FIXED_DIFFERENCES: tuple[tuple[tuple[str, ...], str, str, str, str], ...] = (
    (("transfer", "fcrn"), "pretrained backbone", "ResNet-50, ImageNet weights", "EfficientNet-Lite0, ImageNet weights",
     "3.6, 4.3.2: no ImageNet ResNet-50 weights install offline"),
    (("fcrn",), "FCRN augmentation", "6 augmented copies per image, drawn once (5310 images)",
     "full: a fresh draw for every image at every step; the CPU profiles: none, as their frozen encoder's "
     "features are computed once (fcrn-recipe measures the thesis's copies drawn once, as cached views)", "4.4.2"),
    (("cnn",), "Table 3.3 variants' initialisations", "10 random initialisations per fold (3.3.3)",
     "1 per fold in every profile (the main networks' own runs take cnn.inits)", "3.3.3, 3.3.4"),
    (("cnn", "transfer", "classical"), "grip-classifier data", "ALOI + Newcastle photographs (Table 3.1)",
     "the synthetic turntable library (real sets when given)",
     "3.4: the ALOI grip labels and the Newcastle library are not public"),
    (("fcrn",), "grasp data", "Cornell, 885 images of 240 objects (4.4.1)",
     "synthetic grasp scenes (Cornell when given)", "4.4.1"),
    (("fusion",), "multi-task FCRN", "ResNet-50 encoder trained, 320 px centre crop, Adam lr 1e-3, 60 epochs, "
     "batch 5, 5 augmented copies per image", "the fcrn section's recipe (object-centred crop, M = 5) for fusion.fcrn_epochs "
     "epochs, with the grasp term weighted by fusion.grasp_fg_weight; "
     "no augmentation (depth is not transformed with the image)", "5.2.1, 5.3.4"),
    (("fusion",), "classifier augmentation", "rotation +-60 degrees, translation +-20 px, scale 0.9-1.1, illumination; "
     "5 copies per image (4250 images)", "none: each image once", "5.3.4, 5.3.5"),
    (("fusion",), "grip data", "Cornell with DeGol et al.'s labels (5.3.1)",
     "synthetic grasp scenes labelled by the generator's DeGol rule (Cornell when given)", "5.3.1"),
)


def _lookup(d: dict[str, Any], dotted: str) -> Any:
    for part in dotted.split("."):
        d = d[part]
    return d


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return list(a) == list(b)
    return a == b


def differences(prefixes: tuple[str, ...] = (), profiles: tuple[str, ...] = PROFILES, seed: int = 0):
    """A table (pandas DataFrame) of every setting under ``prefixes`` (e.g. ``("cnn", "transfer")``;
    all when empty) where some profile differs from the thesis or the thesis gives no value,
    with the thesis's value, each profile's and the section; then the fixed differences."""
    import pandas as pd

    cfgs = {p: get_config(p, seed).to_dict() for p in profiles}
    rows = []
    for key, th in THESIS_SETTINGS.items():
        if prefixes and key.split(".")[0] not in prefixes:
            continue
        values = {p: _lookup(c, key) for p, c in cfgs.items()}
        if th.value != NOT_STATED and all(_same(v, th.value) for v in values.values()):
            continue
        shown = {p: (list(v) if isinstance(v, tuple) else v) for p, v in values.items()}
        rows.append({"setting": key, "thesis": "not stated (this book's choice)" if th.value == NOT_STATED else th.value,
                     **shown, "thesis section": th.section + (f": {th.note}" if th.note else "")})
    for concerns, name, thesis, ours, where in FIXED_DIFFERENCES:
        if prefixes and not set(concerns) & set(prefixes):
            continue
        rows.append({"setting": name, "thesis": thesis, **{p: ours for p in profiles}, "thesis section": where})
    return pd.DataFrame(rows).set_index("setting")


def profile_name(profile: str | None = None) -> str:
    """The active profile: ``profile`` if given, else ``$VISGRASP_PROFILE``, else ``fast``."""
    name = (profile or os.environ.get(PROFILE_ENV) or DEFAULT_PROFILE).strip().lower()
    if name not in PROFILES:
        raise ValueError(
            f"unknown profile {name!r} (from {'argument' if profile else PROFILE_ENV}); "
            f"choose one of {', '.join(PROFILES)}"
        )
    return name


def get_config(profile: str | None = None, seed: int | None = None) -> Config:
    """The configuration of a profile; ``seed`` defaults to ``$VISGRASP_SEED`` or 0."""
    name = profile_name(profile)
    if seed is None:
        raw = os.environ.get(SEED_ENV, "0")
        try:
            seed = int(raw)
        except ValueError:
            raise ValueError(f"{SEED_ENV}={raw!r} is not an integer") from None
    return Config(profile=name, seed=int(seed), **_SIZES[name])
