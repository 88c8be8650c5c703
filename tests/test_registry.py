"""Every registered stage and architecture is whole: a model, an oracle, a kernel or a stated "no kernel
yet", a golden set, an RTL builder or a stated "no RTL yet", and the document section the model is the
executable form of (docs/extending.md lists what adding one touches)."""

from __future__ import annotations

import re

import pytest

import golden
import hdl
import kernels
import rtl_model
from tests.helpers import REPO


@pytest.mark.parametrize("name", list(rtl_model.STAGES))
def test_every_stage_is_whole(name):
    stage = rtl_model.STAGES[name]
    assert stage.name == name and stage.title and stage.presets and stage.preset().name in stage.presets
    cfg = stage.preset()
    assert isinstance(cfg, stage.config_type) and isinstance(cfg, rtl_model.StageConfig)
    assert stage.wires(cfg) and all(isinstance(w, rtl_model.Wire) for w in stage.wires(cfg))
    # a model of its own, and an oracle that is not the protocol's placeholder
    assert type(stage).run is not rtl_model.Stage.run
    assert stage.oracle.__module__ == type(stage).__module__ and stage.oracle.__name__.startswith("oracle")
    if stage.takes:
        assert type(stage).run_ptm is not rtl_model.Stage.run_ptm
    # a kernel, registered under its name and with its source, or why not
    if stage.kernel is None:
        assert stage.no_kernel.startswith("no kernel yet") and name not in kernels.STAGE_KERNELS
    else:
        assert (REPO / "kernels" / stage.kernel).is_file() and name in kernels.STAGE_KERNELS
        source = (REPO / "kernels" / stage.kernel).read_text()
        assert re.search(rf"__kernel\b[^;{{]*\bvoid\s+{kernels.STAGE_KERNELS[name].function}\(", source)
    assert name in golden.STAGE_SETS and golden.STAGE_SETS[name].stage is stage
    assert golden.STAGE_SETS[name].kind in golden.SCHEMAS
    if name in hdl.BUILDERS:
        assert not stage.no_rtl
    else:
        assert stage.no_rtl.startswith("no RTL yet")
    doc, section = stage.doc
    headings = [line for line in (REPO / doc).read_text().splitlines() if line.startswith("#")]
    assert any(h.lstrip("#").strip().startswith(section) for h in headings), (doc, section)


@pytest.mark.parametrize("name", list(rtl_model.STAGES))
def test_a_config_survives_its_manifest_and_its_settings(name):
    stage = rtl_model.STAGES[name]
    for preset, cfg in stage.presets.items():
        d = stage.config_dict(cfg)
        again = stage.config_from_dict(d, name=preset) if name == "lookup" else stage.config_from_dict(d)
        assert again == cfg
        assert stage.configure(preset, []) == cfg
    with pytest.raises(rtl_model.ConfigError, match="no such field"):
        stage.configure(None, ["no_such_field=1"])
    with pytest.raises(rtl_model.ConfigError, match=f"unknown {name} datapath"):
        stage.preset("no-such-preset")


@pytest.mark.parametrize("name", list(rtl_model.ARCHITECTURES))
def test_every_architecture_is_whole(name):
    arch = rtl_model.ARCHITECTURES[name]
    assert (REPO / "kernels" / arch.kernel_header).is_file()
    assert name in hdl.BUILDERS and name in kernels.ENGINES
    assert rtl_model.preset(name).arch == name


def test_the_lists_of_engines_come_from_the_registries():
    stage_kernels = [n for n, k in kernels.STAGE_KERNELS.items() if k.bench is not None]
    assert kernels.ENGINES == tuple(rtl_model.ARCHITECTURES) + ("float32", "probe") + tuple(stage_kernels)
    assert set(kernels.STAGE_KERNELS) == {n for n, s in rtl_model.STAGES.items() if s.kernel is not None}


def test_a_builder_registers_once_and_only_for_what_exists():
    with pytest.raises(ValueError, match="no architecture or stage"):
        hdl._registry.builds("no-such-datapath")
    with pytest.raises(ValueError, match="has a builder already"):
        hdl._registry.builds("mmx")(lambda cfg: None)
    with pytest.raises(rtl_model.ConfigError, match="no RTL builder"):
        hdl.generate(rtl_model.STAGES["shader"].preset())
