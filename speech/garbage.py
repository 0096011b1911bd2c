"""Garbage words: what else a person may say, as competitors of the commands in a grammar.

A grammar that holds only the commands maps any speech to its nearest command. Rejection here
adds, as alternatives of the whole utterance, (1) the most frequent English words and (2) the
frequent words that sound nearly like a command (one phone substituted: "stock" and "step" for
"stop", "go" for "no"), ranked by the unigram probability of the generic English language model.
An out-of-vocabulary word then has a better match than the nearest command. Words one phone
longer or shorter ("stomp", "bright", "resumed") are not taken: measured, they stole a command
from its speaker far more often than they caught an out-of-vocabulary word. Homophones of
one-word commands ("write" for "right") are left out: no acoustics can tell them.
"""

from __future__ import annotations

import re
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from speech.vocabulary import Vocabulary

#: Changes whenever garbage_words would give another list for the same inputs (cache key).
GARBAGE_VERSION = 2

_WORD = re.compile(r"[a-z][a-z']*")
_VARIANT = re.compile(r"\(\d+\)$")


@dataclass(frozen=True, kw_only=True)
class Lexicon:
    """Words with their pronunciations (ARPAbet phones) and unigram log-probabilities."""

    pronunciations: dict[str, tuple[tuple[str, ...], ...]]
    log_prob: dict[str, float]  # [log, the LM's base] unigram probability, present words only

    @staticmethod
    def read_dictionary(path: Path) -> dict[str, tuple[tuple[str, ...], ...]]:
        """A CMU-style dictionary ("word(2) P H O N E S" lines) as word -> pronunciations."""
        prons: dict[str, list[tuple[str, ...]]] = defaultdict(list)
        for line in path.read_text(errors="replace").splitlines():
            word, *phones = line.split()
            word = _VARIANT.sub("", word)
            if phones and _WORD.fullmatch(word):
                prons[word].append(tuple(phones))
        return {w: tuple(p) for w, p in prons.items()}

    def ranked(self) -> list[str]:
        """Words of the language model, most probable first."""
        return sorted(self.log_prob, key=lambda w: -self.log_prob[w])


def one_substitution_apart(a: tuple[str, ...], b: tuple[str, ...]) -> bool:
    """True if b is a with exactly one phone substituted."""
    return len(a) == len(b) and sum(x != y for x, y in zip(a, b, strict=True)) == 1


def garbage_words(
    vocabulary: Vocabulary,
    lexicon: Lexicon,
    *,
    frequent: int,  # [words] the most frequent words taken
    near_pool: int,  # [words] near misses are looked for among this many most frequent words
) -> list[str]:
    """Frequent words and near misses of the commands, without one-word commands or homophones.

    A garbage word is an alternative for a whole utterance, so a word that is only a part of
    longer phrases ("go" of "go there", "start" of "start collaboration") stays garbage: said
    alone, it is not a command.
    """
    singles = {phrase for phrase in vocabulary.phrases if " " not in phrase}
    command_prons = {p for w in singles for p in lexicon.pronunciations.get(w, ()) if p}
    # A near miss is measured against the single-word phrases and the longer words of phrases
    # (three phones or more): the neighbours of "it" or "me" are half the dictionary.
    targets = {
        p
        for phrase in vocabulary.phrases
        for w in phrase.split(" ")
        for p in lexicon.pronunciations.get(w, ())
        if " " not in phrase or len(p) >= 3
    }
    out: list[str] = []
    for rank, word in enumerate(lexicon.ranked()[:near_pool]):
        prons = lexicon.pronunciations.get(word, ())
        if word in singles or any(p in command_prons for p in prons):
            continue
        if rank < frequent or any(one_substitution_apart(p, t) for p in prons for t in targets):
            out.append(word)
    return out
