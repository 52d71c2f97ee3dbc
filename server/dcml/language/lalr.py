"""The LALR(1) driver: runs lark's parse table for `grammar/dcml.lark` over a token list.

lark computes the table and the callbacks that build our nodes; this loop only replaces lark's
general-purpose one, which looks rules up by hashing them on every reduction and calls a wrapper
for every single-child rule of the precedence chain. Here each table entry is resolved once, and
single-child reductions pass their child through. A parse error names the index of the token
at which it happened, which error recovery needs.
"""

from __future__ import annotations

from lark import Token
from lark.parse_tree_builder import ExpandSingleChild
from lark.parsers.lalr_analysis import Shift

_PASS = object()  # marks a single-child rule whose value is its child


class ParseError(Exception):
    def __init__(self, index: int, token: Token, expected: frozenset[str]) -> None:
        super().__init__(f"unexpected {token.type} at token {index}")
        self.index = index
        self.token = token
        self.expected = expected


class LalrDriver:
    def __init__(self, lark_parser) -> None:  # a lark.Lark built with parser="lalr" and a transformer
        lalr = lark_parser.parser.parser
        table = lalr._parse_table
        callbacks = lalr.parser.callbacks
        # Contextual keywords: terminals the parser knows and the lexer does not (`%declare`d in the
        # grammar), each the word of its name in lower case; the lexer gives them as NAME.
        lexed = {t.name for t in lark_parser.lexer_conf.terminals}
        known = {s for actions in table.states.values() for s in actions if s.isupper() and s != "$END"}
        self.contextual: dict[str, str] = {t.lower(): t for t in sorted(known - lexed)}
        self.start_states = table.start_states
        self.end_states = table.end_states
        self.rows: dict = {}
        self.expected: dict = {}
        for state, actions in table.states.items():
            row = {}
            for symbol, (action, arg) in actions.items():
                if action is Shift:
                    row[symbol] = (True, arg)
                else:
                    size = len(arg.expansion)
                    callback = callbacks[arg]
                    if size == 1 and isinstance(callback, ExpandSingleChild):
                        callback = _PASS
                    row[symbol] = (False, (size, callback, arg.origin.name))
            self.rows[state] = row
            self.expected[state] = frozenset(s for s in actions if s.isupper())

    def parse(self, tokens: list[Token], start: str):
        """Parse `tokens` from the start symbol `start`; raise ParseError at the first bad token
        (index len(tokens) means the input ended too early)."""
        rows = self.rows
        contextual = self.contextual
        end_state = self.end_states[start]
        states = [self.start_states[start]]
        values: list = []
        last = tokens[-1] if tokens else None
        eof = Token.new_borrow_pos("$END", "", last) if last is not None else Token("$END", "", 0, 1, 1, 1, 1, 0)
        for index, tok in enumerate([*tokens, eof]):
            kind = tok.type
            while True:
                row = rows[states[-1]]
                action = row.get(kind)
                if action is None:
                    # A name where no name can stand may be a contextual keyword (`in`, `periodic`).
                    word = contextual.get(tok.value) if kind == "NAME" else None
                    if word is None or word not in row:
                        raise ParseError(index, tok, self.expected[states[-1]])
                    tok = Token.new_borrow_pos(word, tok.value, tok)
                    kind = word
                    continue
                shift, arg = action
                if shift:
                    states.append(arg)
                    values.append(tok)
                    break
                size, callback, origin = arg
                if callback is _PASS:
                    del states[-1]
                    value = values.pop()
                else:
                    if size:
                        children = values[-size:]
                        del states[-size:]
                        del values[-size:]
                    else:
                        children = []
                    value = callback(children)
                new_state = rows[states[-1]][origin][1]
                states.append(new_state)
                values.append(value)
                if kind == "$END" and new_state == end_state:
                    return value
