"""The scenario sets behind each paper's comparison figures (``robotctl figures PAPER``)."""
from __future__ import annotations

from pathlib import Path

from robotctl_ros.params import ParameterError

#: paper -> (what is compared, scenario stems in config/, the first drawn on top)
PAPERS: dict[str, tuple[str, tuple[str, ...]]] = {
    "scara": ("seed 000 a: RBFNN fuzzy SMC vs sign SMC on the SCARA",
              ("scara_rbfnn_fsmc", "scara_smc")),
    "planar": ("seed 001: AFISMC vs ISMC on the perturbed planar arm",
               ("planar_afismc_perturbed", "planar_ismc_perturbed")),
    "flexible": ("seed 002: ABSMC (BLF, QF) vs PD on the flexible link, observed rates",
                 ("flexible_absmc_blf_observer", "flexible_absmc_qf_observer",
                  "flexible_pd_observer")),
    "puma": ("seed 003: FS robust impedance vs the voltage-based impedance control of [1], "
             "PUMA 560 with PMDC motors against a wall",
             ("puma_fs_impedance", "puma_voltage_impedance")),
    "two_link": ("seed 000 b: impedance control by tracking an impedance trajectory on the "
                 "two-link flexible arm vs the rigid-model baseline",
                 ("two_link_flexible_impedance", "two_link_rigid_impedance")),
}


def config_dir() -> Path:
    """The scenario directory: the installed share/robotctl_ros/config if ament knows the
    package, else the source tree's config/."""
    try:
        from ament_index_python.packages import get_package_share_directory
        share = Path(get_package_share_directory("robotctl_ros")) / "config"
        if share.is_dir():
            return share
    except (ImportError, LookupError, ValueError, OSError):  # no ament, no AMENT_PREFIX_PATH
        pass
    return Path(__file__).resolve().parents[1] / "config"


def paper_scenarios(paper: str, config: Path | None = None) -> tuple[str, list[Path]]:
    """(title, scenario paths) of ``paper``, or a ParameterError naming it."""
    if paper not in PAPERS:
        raise ParameterError("paper", f"unknown paper {paper!r}; known: {sorted(PAPERS)}")
    title, stems = PAPERS[paper]
    root = config or config_dir()
    paths = [root / f"{stem}.yaml" for stem in stems]
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise ParameterError("--config", f"scenario files {missing} not found")
    return title, paths
