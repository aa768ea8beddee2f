"""A small strict parser of the Prometheus text exposition format 0.0.4, for
the metrics tests: stricter than Prometheus itself, so that anything it
accepts a real scraper accepts too. Standard library only.

parse(text) -> {family: Family}; raises ExpositionError("LINE: reason")."""

import math
import re

NAME = r"[a-zA-Z_:][a-zA-Z0-9_:]*"
LABEL_NAME = r"[a-zA-Z_][a-zA-Z0-9_]*"
SAMPLE = re.compile(rf"^({NAME})(?:\{{(.*)\}})? (\S+)$")
LABEL = re.compile(rf'({LABEL_NAME})="((?:[^"\\\n]|\\[\\"n])*)"')
TYPES = ("counter", "gauge", "histogram", "summary", "untyped")


class ExpositionError(Exception):
    pass


class Family:
    def __init__(self, name):
        self.name = name
        self.type = None
        self.help = None
        self.samples = []  # (sample name, labels dict, value)

    def value(self, sample_name=None, **labels):
        """The one sample of that name (default: the family's) whose labels include `labels`."""
        want = sample_name or self.name
        hits = [v for n, l, v in self.samples if n == want and all(l.get(k) == x for k, x in labels.items())]
        if len(hits) != 1:
            raise KeyError(f"{want}{labels}: {len(hits)} samples")
        return hits[0]


def _value(text, where):
    if text in ("NaN", "+Inf", "-Inf"):
        return float(text.replace("Inf", "inf").replace("NaN", "nan"))
    if not re.fullmatch(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?", text):
        raise ExpositionError(f"{where}: '{text}' is not a number")
    return float(text)


def _labels(text, where):
    out = {}
    if text is None or text == "":
        return out
    pos = 0
    while True:
        m = LABEL.match(text, pos)
        if not m:
            raise ExpositionError(f"{where}: bad label at '{text[pos:pos + 30]}'")
        key = m.group(1)
        if key in out:
            raise ExpositionError(f"{where}: label {key} twice")
        out[key] = m.group(2).replace('\\"', '"').replace("\\n", "\n").replace("\\\\", "\\")
        pos = m.end()
        if pos == len(text):
            return out
        if text[pos] != ",":
            raise ExpositionError(f"{where}: expected ',' after label {key}")
        pos += 1


def _family_of(sample_name, families):
    if sample_name in families:
        return sample_name
    for suffix in ("_bucket", "_sum", "_count"):
        base = sample_name[: -len(suffix)] if sample_name.endswith(suffix) else None
        if base and base in families and families[base].type in ("histogram", "summary"):
            return base
    return None


def parse(text, allow_eof=False):
    """Every line a HELP, a TYPE, or a sample `name{labels} value`; HELP and
    TYPE once per family and before its samples; a family's samples
    together; no duplicate series; counters >= 0; histograms with ascending
    le, cumulative buckets, +Inf equal to _count, and _sum. `allow_eof`:
    a last line `# EOF` (the server's end of a multi-line reply)."""
    if not text.endswith("\n"):
        raise ExpositionError("end: the text does not end in a newline")
    lines = text[:-1].split("\n")
    if allow_eof:
        if not lines or lines[-1] != "# EOF":
            raise ExpositionError(f"{len(lines)}: the last line is not '# EOF'")
        lines = lines[:-1]
    families = {}
    order = []  # families in the order their samples appear
    seen_series = set()
    for n, line in enumerate(lines, 1):
        where = str(n)
        if line == "":
            raise ExpositionError(f"{where}: empty line")
        if line.startswith("#"):
            m = re.fullmatch(rf"# (HELP|TYPE) ({NAME}) ?(.*)", line)
            if not m:
                raise ExpositionError(f"{where}: comment that is neither HELP nor TYPE: '{line}'")
            kind, name, rest = m.groups()
            fam = families.setdefault(name, Family(name))
            if fam.samples:
                raise ExpositionError(f"{where}: {kind} of {name} after its samples")
            if kind == "TYPE":
                if fam.type is not None:
                    raise ExpositionError(f"{where}: second TYPE of {name}")
                if rest not in TYPES:
                    raise ExpositionError(f"{where}: unknown type '{rest}'")
                fam.type = rest
            else:
                if fam.help is not None:
                    raise ExpositionError(f"{where}: second HELP of {name}")
                fam.help = rest
            continue
        m = SAMPLE.match(line)
        if not m:
            raise ExpositionError(f"{where}: not 'name{{labels}} value': '{line}'")
        sample_name, label_text, value_text = m.groups()
        labels = _labels(label_text, where)
        value = _value(value_text, where)
        fname = _family_of(sample_name, families)
        if fname is None or families[fname].type is None:
            raise ExpositionError(f"{where}: sample {sample_name} without a TYPE before it")
        fam = families[fname]
        if order and order[-1] != fname:
            if fname in order:
                raise ExpositionError(f"{where}: samples of {fname} are not together")
        if not order or order[-1] != fname:
            order.append(fname)
        series = (sample_name, tuple(sorted(labels.items())))
        if series in seen_series:
            raise ExpositionError(f"{where}: {sample_name}{labels} twice")
        seen_series.add(series)
        if fam.type == "counter" and not (value >= 0 and math.isfinite(value)):
            raise ExpositionError(f"{where}: counter {sample_name} = {value}")
        if fam.type == "histogram" and sample_name == fname:
            raise ExpositionError(f"{where}: histogram sample without _bucket/_sum/_count")
        fam.samples.append((sample_name, labels, value))
    for fam in families.values():
        if fam.type is None:
            raise ExpositionError(f"{fam.name}: HELP without TYPE")
        if fam.type == "histogram":
            _check_histogram(fam)
    return families


def _check_histogram(fam):
    groups = {}
    for name, labels, value in fam.samples:
        key = tuple(sorted((k, v) for k, v in labels.items() if k != "le"))
        g = groups.setdefault(key, {"buckets": [], "sum": None, "count": None})
        if name == fam.name + "_bucket":
            if "le" not in labels:
                raise ExpositionError(f"{fam.name}: a bucket without le")
            g["buckets"].append((_value(labels["le"], fam.name + " le"), value))
        elif name == fam.name + "_sum":
            g["sum"] = value
        elif name == fam.name + "_count":
            g["count"] = value
    if not groups:
        raise ExpositionError(f"{fam.name}: histogram without samples")
    for key, g in groups.items():
        b = g["buckets"]
        if not b or b[-1][0] != math.inf:
            raise ExpositionError(f"{fam.name}{dict(key)}: the last bucket is not le=\"+Inf\"")
        for (le0, c0), (le1, c1) in zip(b, b[1:]):
            if not le1 > le0:
                raise ExpositionError(f"{fam.name}{dict(key)}: le not ascending ({le0}, {le1})")
            if c1 < c0:
                raise ExpositionError(f"{fam.name}{dict(key)}: buckets not cumulative ({c0} then {c1})")
        if g["count"] is None or g["sum"] is None:
            raise ExpositionError(f"{fam.name}{dict(key)}: no _count or no _sum")
        if b[-1][1] != g["count"]:
            raise ExpositionError(f"{fam.name}{dict(key)}: +Inf bucket {b[-1][1]} != _count {g['count']}")
