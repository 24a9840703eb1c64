"""Snakemake adapter: the Prony card of one bootstrap replicate, as a card file of its own
(the membrane bands run the FE protocol on it as on the workflow's card).

It imports no science module on purpose: its code digest, and so the FE runs downstream of
the card, change only when this file does."""

import json

from smpvisco.core.errors import InputError
from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step

with pipeline_step(snakemake) as log:
    replicate = int(snakemake.wildcards.replicate)
    with open(snakemake.input.replicates) as handle:
        batch = json.load(handle)["replicates"]
    cards = {int(entry["replicate"]): entry["card"] for entry in batch}
    if replicate not in cards:
        raise InputError(
            snakemake.input.replicates, f"no replicate {replicate} (holds {sorted(cards)})"
        )
    atomic_write_json(snakemake.output.card, cards[replicate])
    log.info("card of replicate %d", replicate)
