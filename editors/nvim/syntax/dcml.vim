" Vim syntax file
" Language:    DCML (Differential Constraints Modeling Language), motion models of mobile robots
" Filenames:   *.dcml
" The word lists equal the language core's one table, server/dcml/language/builtins.py
" (KEYWORDS, FUNCTIONS, CONSTANTS), and the contextual keywords the grammar's (`%declare` in
" grammar/dcml.lark); tests/test_editors_nvim.py keeps them equal.

if exists('b:current_syntax')
  finish
endif

let s:cpo_save = &cpo
set cpo&vim

syntax case match

" Keywords: a model, and its sections.
syntax keyword dcmlModel BEGIN nextgroup=dcmlModelName skipwhite skipnl
syntax keyword dcmlModel END
syntax keyword dcmlSection PACKAGE ACTION PARAM CONST CONFIG VAR
syntax match dcmlModelName /\h\w*/ contained

" Built-in functions and predefined constants.
syntax keyword dcmlFunction sin cos tan asin acos atan sinh cosh tanh exp log sqrt abs sign
syntax keyword dcmlFunction atan2 pow hypot min max
syntax keyword dcmlConstant pi e

" The derivative operator: `d(` (a `d` alone is a name, and an error the server reports).
syntax match dcmlDerivative /\<d\ze\s*(/

" Operators and delimiters first: a later match wins where two start together (`.5` is a number).
syntax match dcmlOperator /[-+*\/^=]/
syntax match dcmlDelimiter /[][;:,.]/

" Numbers: 2, 0.5, .5, 1e-3, 2.5E+4 (never the digits of a name).
syntax match dcmlNumber /\%(\w\|\.\)\@1<!\%(\d\+\%(\.\d*\)\=\|\.\d\+\)\%([eE][+-]\=\d\+\)\=/

" A section's list, after its keyword, to its `;` (or to the next keyword when the `;` is missing).
" Only there are `in` and `periodic` keywords, after a declared name, its default or an interval
" (`theta periodic`, `v in [-1, 1]`); listed as names (`PARAM : in, periodic;`) they are names.
syntax region dcmlDeclaration start=/\%(\<\%(ACTION\|PARAM\|CONST\|CONFIG\|VAR\)\>\)\@6<=/
      \ matchgroup=dcmlDelimiter end=/;/
      \ end=/\ze\<\%(BEGIN\|END\|PACKAGE\|ACTION\|PARAM\|CONST\|CONFIG\|VAR\)\>/
      \ contains=@dcmlValue
syntax match dcmlValueKeyword /\%(\%([[:alnum:]_.]\s\+\)\|[)\]]\s*\)\@80<=\<\%(in\|periodic\)\>/ contained
syntax cluster dcmlValue contains=dcmlValueKeyword,dcmlFunction,dcmlConstant,dcmlDerivative,dcmlOperator
syntax cluster dcmlValue add=dcmlDelimiter,dcmlNumber,dcmlDocComment,dcmlBlockComment,dcmlLineComment

" Comments: /** doc */ before BEGIN or a declared name, /* block */ and // line comments.
syntax keyword dcmlTodo TODO FIXME XXX NOTE contained
syntax region dcmlDocComment start=+/\*\*\%(/\)\@!+ end=+\*/+ contains=dcmlTodo,@Spell keepend
syntax region dcmlBlockComment start=+/\*\%(\*\%(/\)\@!\)\@!+ end=+\*/+ contains=dcmlTodo,@Spell keepend
syntax match dcmlLineComment +//.*$+ contains=dcmlTodo,@Spell

" Block comments span lines: find them from the top of the file (models are small).
syntax sync fromstart

highlight default link dcmlModel Keyword
highlight default link dcmlSection Statement
highlight default link dcmlModelName Type
highlight default link dcmlFunction Function
highlight default link dcmlConstant Constant
highlight default link dcmlDerivative Operator
highlight default link dcmlValueKeyword Keyword
highlight default link dcmlNumber Number
highlight default link dcmlOperator Operator
highlight default link dcmlDelimiter Delimiter
highlight default link dcmlTodo Todo
highlight default link dcmlDocComment SpecialComment
highlight default link dcmlBlockComment Comment
highlight default link dcmlLineComment Comment

let b:current_syntax = 'dcml'

let &cpo = s:cpo_save
unlet s:cpo_save
