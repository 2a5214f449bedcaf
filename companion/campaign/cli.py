"""``companion campaign``: verification campaigns at scale (docs/campaigns.md).

    companion campaign run FILE [--workers N] [--dask ADDRESS|local] [--store PATH] [--limit N]
    companion campaign report STORE [--out DIR]
    companion campaign verify STORE [--worst N]     # rerun the worst cases with `companion scenario run`
"""

from __future__ import annotations

import sys
from pathlib import Path


def add_arguments(parser) -> None:
    sub = parser.add_subparsers(dest="campaign_cmd", metavar="ACTION", required=True)
    r = sub.add_parser("run", help="generate the campaign's scenario files and run them (resumes from the store)")
    r.add_argument("file", help="campaign YAML (config/campaigns/)")
    r.add_argument("--workers", type=int, default=None, help="processes or Dask workers (default: all cores)")
    r.add_argument("--dask", default=None, metavar="ADDRESS",
                   help="run on the Dask scheduler at ADDRESS (tcp://host:8786), or 'local' for a LocalCluster")
    r.add_argument("--store", default=None, help="SQLite store (default out/campaign/<name>/campaign.sqlite)")
    r.add_argument("--limit", type=int, default=None, help="run at most N of the pending runs, then stop")
    r.add_argument("--no-progress", action="store_true")
    r.add_argument("--no-report", action="store_true", help="do not write the report at the end")
    r.add_argument("--dry-run", action="store_true", help="write the scenario files and list the runs only")
    p = sub.add_parser("report", help="aggregate a store (no re-running): tables, plots, worst cases")
    p.add_argument("store")
    p.add_argument("--out", default=None, help="folder (default: the store's)")
    v = sub.add_parser("verify", help="rerun the worst cases alone with `companion scenario run`; compare")
    v.add_argument("store")
    v.add_argument("--worst", type=int, default=3)
    v.add_argument("--out", default=None)


def main(args) -> int:
    return {"run": _run, "report": _report, "verify": _verify}[args.campaign_cmd](args)


def default_store(name: str) -> Path:
    return Path("out/campaign") / name / "campaign.sqlite"


def _run(args) -> int:
    from companion.campaign.executors import default_workers, run_tasks
    from companion.campaign.plan import plan
    from companion.campaign.spec import load_campaign
    from companion.campaign.stopping import CampaignStopped
    from companion.campaign.store import Store
    from companion.config import ConfigError

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {args.workers}")
    spec = load_campaign(args.file)
    store_path = Path(args.store) if args.store else default_store(spec.name)
    tasks, skipped = plan(spec, store_path.parent)
    with Store(store_path) as store:
        old = store.meta("campaign")
        if old is not None and old != spec.name:
            raise ConfigError(f"{store_path} holds campaign {old!r}, not {spec.name!r}: use another --store")
        store.set_meta("campaign", spec.name)
        store.set_meta("spec_file", str(Path(args.file).resolve()))
        store.set_meta("worst", spec.worst)
        store.add_tasks(tasks)
        done = store.done_keys()
        n_pending = sum(t.key not in done for t in tasks)
        print(f"campaign {spec.name}: {len(tasks)} runs ({len({t.case_id for t in tasks})} scenario files in "
              f"{store_path.parent / 'scenarios'}, {sum(skipped.values())} infeasible grid points skipped), "
              f"{len(tasks) - n_pending} already in {store_path}, {n_pending} to run", file=sys.stderr)
        if args.dry_run:
            return 0
        workers = args.workers or default_workers()
        before = len(done)
        try:
            summary = run_tasks(tasks, store, workers=workers, dask=args.dask, progress=not args.no_progress,
                                limit=args.limit)
        except CampaignStopped as stop:
            total, finished = store.counts()
            print(f"campaign {spec.name} {stop}: {finished - before} runs stored in this session, {finished} of "
                  f"{total} in {store_path}; the runs in flight were stopped and not stored (their workers "
                  f"terminated). Run the same command to resume.", file=sys.stderr)
            return stop.exit_status
        print(f"ran {summary.ran} ({summary.failed} failed) on {summary.executor} with {summary.workers} workers "
              f"in {summary.wall_s:.1f} s", file=sys.stderr)
        total, finished = store.counts()
    if not args.no_report and finished:
        from companion.campaign.report import write_report

        md = write_report(store_path, store_path.parent)
        print(f"report: {md}", file=sys.stderr)
    return 0 if finished == total else 3


def _report(args) -> int:
    from companion.campaign.report import write_report
    from companion.config import ConfigError

    store = Path(args.store)
    if not store.is_file():
        raise ConfigError(f"{store}: no such store")
    md = write_report(store, Path(args.out) if args.out else store.parent)
    print(md.read_text())
    return 0


def _verify(args) -> int:
    from companion.campaign.report import verify_worst
    from companion.config import ConfigError

    store = Path(args.store)
    if not store.is_file():
        raise ConfigError(f"{store}: no such store")
    rows = verify_worst(store, args.worst, Path(args.out) if args.out else store.parent / "verify")
    bad = 0
    for r in rows:
        print(f"{r['case_id']} [{r['config']}, seed {r['seed']}]: {'reproduced' if r['same'] else 'DIFFERENT'} "
              f"(min distance stored {r['stored_min_m']:.3f} m, rerun {r['rerun_min_m']:.3f} m; collision "
              f"{r['stored_collision']} / {r['rerun_collision']}; score {r['stored_score']} / {r['rerun_score']})")
        bad += not r["same"]
    return 1 if bad else 0
