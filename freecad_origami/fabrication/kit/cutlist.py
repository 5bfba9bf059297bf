"""The cut list of a kit: one row per part, totals, and the CSV text."""
from __future__ import annotations

import csv
import io

import numpy as np

__all__ = ["cut_list_rows", "cut_list_csv", "CSV_FIELDS"]

CSV_FIELDS = ("part", "sheet", "copies", "panels", "width_mm", "height_mm", "area_mm2",
              "cut_mm", "score_front_mm", "score_back_mm", "labels", "hinge_face",
              "max_gap_mm")


def cut_list_rows(kit):
    """Rows (dicts with :data:`CSV_FIELDS`) per part, then one ``TOTAL`` row. Each row is
    one piece to cut (``copies`` 1: a material that needs two copies of each panel has both
    as parts, P3a and P3b); the TOTAL row's ``copies`` is the copies of each panel."""
    rows = []
    for p in kit.parts:
        P = np.vstack(p.cut_loops)
        w, h = np.ptp(P, axis=0)
        rows.append({
            "part": p.name, "sheet": p.sheet + 1, "copies": 1,
            "panels": " ".join(str(f) for f in p.panels),
            "width_mm": round(float(w), 2), "height_mm": round(float(h), 2),
            "area_mm2": round(p.area, 1), "cut_mm": round(p.cut_length, 1),
            "score_front_mm": round(p.score_length("front"), 1),
            "score_back_mm": round(p.score_length("back"), 1),
            "labels": len(p.labels), "hinge_face": p.hinge_face,
            "max_gap_mm": round(max(p.gaps), 3) if p.gaps else ""})
    s = kit.summary()
    rows.append({"part": "TOTAL", "sheet": s["sheets"], "copies": kit.n_copies,
                 "panels": s["panels"], "width_mm": "", "height_mm": "",
                 "area_mm2": round(sum(p.area for p in kit.parts), 1),
                 "cut_mm": round(s["cut_length_mm"], 1),
                 "score_front_mm": round(s["score_front_mm"], 1),
                 "score_back_mm": round(s["score_back_mm"], 1),
                 "labels": s["labels"], "hinge_face": "",
                 "max_gap_mm": ""})
    return rows


def cut_list_csv(kit):
    """The cut list as CSV text (header, a row per part, the TOTAL row)."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CSV_FIELDS, lineterminator="\n")
    w.writeheader()
    for r in cut_list_rows(kit):
        w.writerow(r)
    return buf.getvalue()
