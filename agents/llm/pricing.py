"""Prices per million tokens, so every result row can carry its cost.

Figures are the providers' published list prices in USD as known when this
table was written (no price can be looked up from the build machines); they
change, so check them, pass your own table to a client (``prices=...``) or
edit :data:`PRICES` at start-up. A model missing from the table costs ``None``
(unknown), never a made-up zero.
"""

from __future__ import annotations

from collections.abc import Mapping

# model name prefix -> (USD per 1M input tokens, USD per 1M output tokens)
PRICES: dict[str, tuple[float, float]] = {
    "claude-opus-4-5": (5.0, 25.0),
    "claude-opus-4": (15.0, 75.0),
    "claude-sonnet-4": (3.0, 15.0),
    "claude-3-7-sonnet": (3.0, 15.0),
    "claude-3-5-sonnet": (3.0, 15.0),
    "claude-haiku-4": (1.0, 5.0),
    "claude-3-5-haiku": (0.8, 4.0),
    "claude-3-haiku": (0.25, 1.25),
    "gpt-4o-mini": (0.15, 0.6),
    "gpt-4o": (2.5, 10.0),
    "gpt-4-turbo": (10.0, 30.0),
    "gpt-4": (30.0, 60.0),
    "gpt-3.5-turbo": (0.5, 1.5),
}

FREE_MODELS = ("scripted",)


def price_of(model: str, prices: Mapping[str, tuple[float, float]] | None = None):
    """The (input, output) price of ``model``: exact name first, else the longest prefix."""
    table = PRICES if prices is None else prices
    if model in table:
        return table[model]
    matches = [name for name in table if model.startswith(name)]
    return table[max(matches, key=len)] if matches else None


def cost_usd(
    model: str,
    input_tokens: int,
    output_tokens: int,
    prices: Mapping[str, tuple[float, float]] | None = None,
) -> float | None:
    if model in FREE_MODELS:
        return 0.0
    price = price_of(model, prices)
    if price is None:
        return None
    return (input_tokens * price[0] + output_tokens * price[1]) / 1e6
