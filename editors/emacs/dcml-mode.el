;;; dcml-mode.el --- Major mode for DCML motion models of mobile robots -*- lexical-binding: t; -*-

;; Version: 0.1.0
;; Package-Requires: ((emacs "27.1"))
;; Keywords: languages, robotics
;; SPDX-License-Identifier: MIT

;;; Commentary:

;; DCML (Differential Constraints Modeling Language) describes the motion model x' = f(x, u; p) of a
;; mobile robot.  This mode gives font-lock, `//' and `/* */' comments (with `/** */' doc comments),
;; and the indentation `dcml fmt' writes: none inside a model; the continuation lines of a list
;; under its first name, those of an equation four spaces in.  Checking, completion, hover, rename, formatting and code generation come
;; from the language server `dcml-lsp', registered with eglot:
;;
;;   (add-to-list 'load-path "/path/to/dcml/editors/emacs")
;;   (require 'dcml-mode)
;;   (add-hook 'dcml-mode-hook #'eglot-ensure)
;;
;; The keyword and function lists equal the language core's one table
;; (server/dcml/language/builtins.py); tests/test_editors_emacs.py keeps them equal.

;;; Code:

(defgroup dcml nil
  "DCML motion models of mobile robots."
  :group 'languages
  :prefix "dcml-")

(defcustom dcml-indent-offset 4
  "Indentation of the continuation lines of an equation (`dcml fmt' uses 4)."
  :type 'integer
  :safe #'integerp)

(defcustom dcml-lsp-command '("dcml-lsp" "--stdio")
  "The command line of the DCML language server, for eglot.
For a virtual environment, e.g. (\"/path/to/.venv/bin/dcml-lsp\" \"--stdio\").
Eglot reads it each time it connects."
  :type '(repeat string))

(defconst dcml-lsp-install-hint
  "pip install -e '.[lsp]' in a clone of the dcml repository; or pip install '<dcml wheel file>[lsp]'; or pip install 'dcml[lsp] @ git+<repository URL>'"
  "How to install the language server (the same words as dcml/lsp/install.py).
dcml is not on PyPI: these are the installs that work.")

(defconst dcml-model-keywords '("BEGIN" "END")
  "Keywords that open and close a model.")

(defconst dcml-section-keywords '("PACKAGE" "ACTION" "PARAM" "CONST" "CONFIG" "VAR")
  "Keywords that open a section, in the order of the core's table.
tests/test_one_source.py keeps this list equal to it.")

(defconst dcml-keywords (append dcml-model-keywords dcml-section-keywords)
  "The reserved keywords of DCML (upper case).")

(defconst dcml-declaration-keywords '("in" "periodic")
  "Keywords only in a declaration, after a declared name, its default or limits.
`theta periodic', `v in [-1, 1]'; anywhere else (`PARAM : in, periodic;') they
are names.  They are the grammar's contextual keywords (`%declare' in
grammar/dcml.lark); tests/test_editors_emacs.py keeps this list equal to it.")

(defconst dcml-functions
  '("sin" "cos" "tan" "asin" "acos" "atan" "sinh" "cosh" "tanh" "exp" "log" "sqrt" "abs" "sign"
    "atan2" "pow" "hypot" "min" "max")
  "The built-in functions of DCML.")

(defconst dcml-constants '("pi" "e")
  "The predefined constants of DCML.")

(defconst dcml--name-re "[A-Za-z_][A-Za-z0-9_]*"
  "A name (the grammar's NAME terminal).")

(defconst dcml--number-re
  (concat "\\(?:^\\|[^A-Za-z0-9_.]\\)"
          "\\(\\(?:[0-9]+\\(?:\\.[0-9]*\\)?\\|\\.[0-9]+\\)\\(?:[eE][+-]?[0-9]+\\)?\\)")
  "A number (the grammar's NUMBER terminal, group 1).
It follows a character that is not part of a name.")

(defvar dcml-mode-map
  (let ((map (make-sparse-keymap)))
    (define-key map (kbd "C-c C-g") #'dcml-generate)
    (define-key map (kbd "C-c C-p") #'dcml-preview)
    (define-key map (kbd "C-c C-f") #'dcml-format-buffer)
    (define-key map (kbd "C-c C-s") #'dcml-simulate)
    (define-key map (kbd "C-c C-l") #'dcml-plan)
    (define-key map (kbd "C-c C-t") #'dcml-track)
    (define-key map (kbd "C-c C-a") #'dcml-analyze)
    (define-key map (kbd "C-c C-k") #'dcml-cancel)
    (define-key map (kbd "C-c C-e") #'dcml-lens)
    map)
  "Keymap of `dcml-mode'.")

(defvar dcml-mode-syntax-table
  (let ((table (make-syntax-table)))
    ;; `//' line comments and `/* */' block comments (style b for the line comment).
    (modify-syntax-entry ?/ ". 124b" table)
    (modify-syntax-entry ?* ". 23" table)
    (modify-syntax-entry ?\n "> b" table)
    (modify-syntax-entry ?\r "> b" table)
    (modify-syntax-entry ?_ "_" table)
    (dolist (char '(?+ ?- ?= ?^ ?\; ?: ?, ?.))
      (modify-syntax-entry char "." table))
    (modify-syntax-entry ?\" "." table)
    (modify-syntax-entry ?' "." table)
    table)
  "Syntax table of `dcml-mode'.")

(defvar dcml-font-lock-keywords
  `((,(concat "\\_<\\(BEGIN\\)\\_>\\(?:[ \t]+\\(" dcml--name-re "\\)\\)?")
     (1 font-lock-keyword-face)
     (2 font-lock-type-face nil t))
    (,(regexp-opt (remove "BEGIN" dcml-keywords) 'symbols) . font-lock-keyword-face)
    ("\\_<\\(d\\)[ \t]*(" 1 font-lock-keyword-face)
    (,(regexp-opt dcml-functions 'symbols) . font-lock-builtin-face)
    (,(regexp-opt dcml-constants 'symbols) . font-lock-constant-face)
    (dcml--declaration-keyword-matcher . font-lock-keyword-face)
    (,dcml--number-re 1 font-lock-constant-face))
  "Font-lock rules of `dcml-mode'.")

(defun dcml--declaration-keyword-p (start)
  "Non-nil when the `in' or `periodic' at START is a keyword.
It follows a name, a number or a closing bracket (with a blank after a name or
a number), in the list of a section that declares names."
  (save-excursion
    (goto-char start)
    (skip-chars-backward " \t")
    (and (or (and (< (point) start) (memq (char-before) '(?. ?_)))
             (and (< (point) start) (char-before) (eq (char-syntax (char-before)) ?w))
             (memq (char-before) '(?\) ?\])))
         (let ((head (progn (goto-char start) (dcml--statement-head))))
           (and head (not (equal head "PACKAGE")))))))

(defun dcml--declaration-keyword-matcher (limit)
  "Font-lock matcher: the next keyword `in' or `periodic' before LIMIT.
See `dcml--declaration-keyword-p'; the same words elsewhere are names."
  (let ((words (regexp-opt dcml-declaration-keywords 'symbols)) found)
    (while (and (not found) (re-search-forward words limit t))
      (let ((data (match-data)) (start (match-beginning 0)))
        (when (and (not (nth 8 (save-excursion (syntax-ppss start))))
                   (dcml--declaration-keyword-p start))
          (setq found t))
        (set-match-data data)))
    found))

(defun dcml--syntactic-face (state)
  "The face of the comment described by STATE (from `parse-partial-sexp').
A `/** */' comment (not `/**/') documents the model or the name after it."
  (if (and (nth 4 state)
           (save-excursion
             (goto-char (nth 8 state))
             (and (looking-at "/\\*\\*") (not (looking-at "/\\*\\*/")))))
      font-lock-doc-face
    font-lock-comment-face))

(defun dcml--in-comment-p (&optional pos)
  "Non-nil when POS (default: point) is inside a comment."
  (nth 4 (syntax-ppss pos)))

(defun dcml--statement-done-p ()
  "Return non-nil when the code before point ends a statement or opens a model.
Point is moved back over white space and comments."
  (forward-comment (- (point)))
  (or (bobp)
      (eq (char-before) ?\;)
      (looking-back (concat "\\_<BEGIN\\_>\\(?:[ \t\n]+" dcml--name-re "\\)?")
                    (line-beginning-position 0))))

(defun dcml--statement-head ()
  "Return the keyword that opens the statement before point, or nil.
Point is at the start of a continuation line; a section keyword is returned,
anything else (an equation) gives nil."
  (save-excursion
    (let ((found nil))
      (while (and (not found) (re-search-backward "\\(;\\)\\|\\_<BEGIN\\_>" nil t))
        (unless (nth 8 (syntax-ppss))
          (setq found (if (match-beginning 1) 'end 'begin))))
      (cond ((eq found 'end) (forward-char 1))
            ((eq found 'begin)
             (forward-char 5)
             (forward-comment (buffer-size))
             (skip-chars-forward "A-Za-z0-9_"))
            (t (goto-char (point-min))))
      (forward-comment (buffer-size))
      (and (looking-at (regexp-opt dcml-section-keywords 'symbols))
           (match-string-no-properties 0)))))

(defun dcml--trailing-comment-column ()
  "Return the column of a `//' comment on the line above, if it is not at column 0."
  (save-excursion
    (forward-line -1)
    (let ((end (line-end-position)) column)
      (while (and (not column) (search-forward "//" end t))
        (let ((start (nth 8 (syntax-ppss))))
          (when (and start (eq (char-after (1+ start)) ?/))
            ;; Code points, as `dcml fmt' counts them.
            (setq column (- start (line-beginning-position))))))
      (and column (> column 0) column))))

(defun dcml-calculate-indentation ()
  "Return the indentation of the current line, as `dcml fmt' lays it out.
None inside a model; the continuation lines of a list line up under its first
name (after `ACTION : '), those of an equation are indented by
`dcml-indent-offset'.  An indented `//' line right below a trailing `//'
comment lines up with it.  Return nil inside a block comment, whose lines keep
their indentation."
  (save-excursion
    (beginning-of-line)
    (let ((indented (> (current-indentation) 0)))
      (cond
       ((dcml--in-comment-p) nil)
       ((progn (skip-chars-forward " \t")
               (looking-at "\\_<\\(?:BEGIN\\|END\\)\\_>"))
        0)
       ((and indented (looking-at "//") (dcml--trailing-comment-column)))
       ((progn (beginning-of-line) (dcml--statement-done-p)) 0)
       (t (let ((head (progn (beginning-of-line) (dcml--statement-head))))
            (if head (+ (length head) 3) dcml-indent-offset)))))))

(defun dcml-indent-line ()
  "Indent the current line as `dcml fmt' would (see `dcml-calculate-indentation')."
  (interactive)
  (let ((column (dcml-calculate-indentation)))
    (if (null column)
        'noindent
      (let ((offset (- (current-column) (current-indentation))))
        (indent-line-to column)
        (when (> offset 0)
          (forward-char offset))))))

(declare-function eglot-managed-p "eglot")
(declare-function eglot-format-buffer "eglot")
(declare-function eglot-current-server "eglot")
(declare-function eglot--TextDocumentIdentifier "eglot")
(declare-function jsonrpc-request "jsonrpc")
(declare-function jsonrpc-notify "jsonrpc")
(declare-function jsonrpc-async-request "jsonrpc")
(declare-function jsonrpc--async-request-1 "jsonrpc")
(require 'cl-lib)
(require 'seq)

(defconst dcml-targets '("java" "python" "c" "cpp" "casadi")
  "The code generation targets of the language server.")

(defconst dcml--target-modes
  '(("java" . java-mode) ("python" . python-mode) ("c" . c-mode) ("cpp" . c++-mode) ("casadi" . python-mode))
  "The major mode of the generated code of each target.")

(defun dcml--read-target (&optional targets prompt)
  "Ask for a code generation target among TARGETS (default `dcml-targets').
PROMPT defaults to \"DCML target: \"."
  (let ((targets (or targets dcml-targets)))
    (completing-read (or prompt "DCML target: ") targets nil t nil nil (car targets))))

(defun dcml--error-text (message)
  "The server's MESSAGE of a failed request as one line.
A message that names dcml already gets no second \"DCML:\"."
  (let ((line (string-trim (replace-regexp-in-string "[ \t]*\n[ \t]*" " " (format "%s" (or message ""))))))
    (cond ((string= line "") "DCML: the request failed")
          ((string-match-p "\\`dcml[.: ]" line) line)
          (t (concat "DCML: " line)))))

(defun dcml--request (server method params)
  "`jsonrpc-request' of METHOD with PARAMS to SERVER.
A failure signals a `user-error' with the server's one-line message, not a
raw `jsonrpc-error'."
  (condition-case err
      (jsonrpc-request server method params)
    (jsonrpc-error
     (user-error "%s" (dcml--error-text (alist-get 'jsonrpc-error-message (cdr err)))))))

(defun dcml--execute (command arguments)
  "Run the server's COMMAND with ARGUMENTS (a plist) for the current buffer."
  (let ((server (and (fboundp 'eglot-current-server) (eglot-current-server))))
    (unless server
      (user-error "The DCML language server is not connected (M-x eglot)"))
    (dcml--request server :workspace/executeCommand
                   (list :command command
                         :arguments (vector (append (eglot--TextDocumentIdentifier) arguments))))))

(defun dcml--plist-pairs (plist)
  "Return the (NAME . VALUE) pairs of PLIST, a JSON object with keyword keys."
  (let (pairs)
    (while plist
      (push (cons (substring (symbol-name (car plist)) 1) (cadr plist)) pairs)
      (setq plist (cddr plist)))
    (nreverse pairs)))

(defun dcml-generate (target &optional model)
  "Generate TARGET code for the models of this file (or MODEL), in the workspace.
The server writes into its output directory (setting `outputDirectory',
default generated/) and never overwrites a file it did not generate."
  (interactive (list (dcml--read-target)))
  (let* ((answer (dcml--execute "dcml.generate" (append (list :target target) (and model (list :model model)))))
         (files (append (plist-get answer :files) nil)))
    (message "DCML: wrote %d file%s: %s" (length files) (if (= (length files) 1) "" "s")
             (mapconcat #'identity files ", "))
    files))

(defun dcml-preview (target &optional model)
  "Show the TARGET code generated for the models of this file (or MODEL).
Nothing is written."
  (interactive (list (dcml--read-target)))
  (let* ((answer (dcml--execute "dcml.preview" (append (list :target target) (and model (list :model model)))))
         (files (dcml--plist-pairs (plist-get answer :files)))
         (buffer (get-buffer-create (format "*DCML %s*" target))))
    (with-current-buffer buffer
      (let ((inhibit-read-only t))
        (erase-buffer)
        (dolist (file files)
          (when (cdr files)
            (insert (if (equal target "python") "# " "// ") "==== " (car file) " ====\n"))
          (insert (cdr file))
          (unless (bolp) (insert "\n")))
        (goto-char (point-min))
        (let ((mode (cdr (assoc target dcml--target-modes))))
          (if (fboundp mode) (funcall mode) (fundamental-mode)))
        (setq buffer-read-only t)
        (set-buffer-modified-p nil)))
    (display-buffer buffer)
    buffer))

(defconst dcml-motion-commands
  '(("dcml.simulate" . "Simulate") ("dcml.plan" . "Plan") ("dcml.track" . "Track") ("dcml.analyze" . "Analyze"))
  "The server's motion commands and their titles.
The server's contract: dcml/motion_contract.py, docs/commands.md.")

(defcustom dcml-motion-timeout 600
  "Seconds to wait for a simulation, a plan or an analysis."
  :type 'number)

(defcustom dcml-motion-wait t
  "Whether the motion commands wait for their answer.
t: they wait; \\[keyboard-quit] cancels the command (a plan stops and shows its
best path so far), a second \\[keyboard-quit] stops waiting (the answer is shown
when it comes).  nil: they return at once, the answer is shown when it comes,
and \\[dcml-cancel] cancels.  Either way the server's progress is in the mode line."
  :type 'boolean)

(cl-defstruct (dcml--run (:constructor dcml--run-create))
  "A motion request under way."
  server id command title done answer error waiting cancelling)

(defvar dcml--running nil
  "The motion requests under way (`dcml--run' objects), newest first.")

(defvar dcml--progress nil
  "The server's work-done progress: (TOKEN TITLE PERCENTAGE MESSAGE) lists.")

(defvar dcml-mode-line-progress nil
  "The motion commands' progress in the mode line (the server's $/progress).")
(put 'dcml-mode-line-progress 'risky-local-variable t)

(add-to-list 'mode-line-misc-info '(dcml-mode-line-progress (" [" dcml-mode-line-progress "] ")) t)

(defconst dcml--request-cancelled -32800
  "JSON-RPC's RequestCancelled (motion_contract.REQUEST_CANCELLED).")

(defun dcml--progress-update (token value)
  "Record the $/progress VALUE (a plist) of TOKEN; show it in the mode line."
  (let ((kind (plist-get value :kind))
        (entry (assoc token dcml--progress)))
    (cond ((equal kind "begin")
           (setq dcml--progress (cons (list token (plist-get value :title) (plist-get value :percentage)
                                            (plist-get value :message))
                                      (assoc-delete-all token dcml--progress))))
          ((and (equal kind "report") entry)
           (when (plist-get value :percentage) (setf (nth 2 entry) (plist-get value :percentage)))
           (when (plist-get value :message) (setf (nth 3 entry) (plist-get value :message))))
          ((equal kind "end")
           (setq dcml--progress (assoc-delete-all token dcml--progress)))))
  (setq dcml-mode-line-progress
        (and dcml--progress
             (mapconcat (lambda (entry)
                          (concat (nth 1 entry)
                                  (if (numberp (nth 2 entry)) (format " %d%%" (nth 2 entry)) "")
                                  (if (and (stringp (nth 3 entry)) (not (string= (nth 3 entry) "")))
                                      (concat " " (nth 3 entry))
                                    "")))
                        (reverse dcml--progress) "; ")))
  (force-mode-line-update t))

(defconst dcml--model-regexp "^[ \t]*BEGIN[ \t]+\\([A-Za-z_][A-Za-z0-9_]*\\)"
  "A model's first line; group 1 is its name.")

(defun dcml--models ()
  "The names of the models of this buffer, in order."
  (let (names)
    (save-excursion
      (goto-char (point-min))
      (while (re-search-forward dcml--model-regexp nil t)
        (unless (dcml--in-comment-p (match-beginning 1))
          (cl-pushnew (match-string-no-properties 1) names :test #'equal))))
    (nreverse names)))

(defun dcml--model-at-point ()
  "The model around point (the nearest BEGIN above it).
Else the buffer's only model, or one asked for."
  (or (save-excursion
        (end-of-line)
        (and (re-search-backward dcml--model-regexp nil t) (match-string-no-properties 1)))
      (let ((models (dcml--models)))
        (cond ((null models) (user-error "DCML: this buffer has no model (BEGIN Name ... END;)"))
              ((null (cdr models)) (car models))
              (t (completing-read "DCML model: " models nil t))))))

(defun dcml--lens-scenario (command model)
  "The scenario the server's code lens for COMMAND on MODEL carries, or nil."
  (let ((lenses (dcml--request (eglot-current-server) :textDocument/codeLens
                               (list :textDocument (eglot--TextDocumentIdentifier))))
        found)
    (seq-doseq (lens lenses)
      (let* ((cmd (plist-get lens :command))
             (args (and cmd (plist-get cmd :arguments)))
             (first (and args (> (length args) 0) (aref args 0))))
        (when (and (not found) first (equal (plist-get cmd :command) command)
                   (equal (plist-get first :model) model))
          (setq found (plist-get first :scenario)))))
    found))

(defun dcml--point-plist (text)
  "\"theta=0.5 x=1\" as (:theta 0.5 :x 1.0); nil for an empty TEXT."
  (let (point)
    (dolist (word (split-string (or text "")))
      (unless (string-match "\\`\\([A-Za-z_][A-Za-z0-9_]*\\)=\\(.+\\)\\'" word)
        (user-error "DCML: `%s' is not NAME=NUMBER, e.g. theta=0.5" word))
      (let ((name (match-string 1 word)) (value (match-string 2 word)))
        (unless (string-match-p "\\`[-+]?\\([0-9]+\\.?[0-9]*\\|\\.[0-9]+\\)\\([eE][-+]?[0-9]+\\)?\\'" value)
          (user-error "DCML: `%s' is not a number" value))
        (setq point (append point (list (intern (concat ":" name)) (float (string-to-number value)))))))
    point))

(defun dcml--send (server method params success error)
  "Send METHOD with PARAMS to SERVER, without waiting.
SUCCESS is called with the result, ERROR with (CODE MESSAGE).  Return the
request's id (nil when this jsonrpc does not tell it: no cancel then)."
  (let ((on-error (lambda (e) (funcall error (list (plist-get e :code) (plist-get e :message)))))
        (on-timeout (lambda () (funcall error (list nil (format "no answer in %s s (`dcml-motion-timeout')"
                                                               dcml-motion-timeout))))))
    (if (fboundp 'jsonrpc--async-request-1)  ; it returns (ID TIMER)
        (car (jsonrpc--async-request-1 server method params :success-fn success :error-fn on-error
                                       :timeout-fn on-timeout :timeout dcml-motion-timeout))
      (jsonrpc-async-request server method params :success-fn success :error-fn on-error
                             :timeout-fn on-timeout :timeout dcml-motion-timeout)
      nil)))

(defun dcml--cancel-run (run)
  "Ask the server to cancel RUN ($/cancelRequest).
A plan answers with its best path so far."
  (cond ((null (dcml--run-id run))
         (message "DCML: %s cannot be cancelled from here (this jsonrpc gives no request id)" (dcml--run-title run)))
        ((dcml--run-cancelling run)
         (message "DCML: %s is stopping already" (dcml--run-title run)))
        (t
         (setf (dcml--run-cancelling run) t)
         (jsonrpc-notify (dcml--run-server run) :$/cancelRequest (list :id (dcml--run-id run)))
         (message "DCML: %s" (if (equal (dcml--run-command run) "dcml.plan")
                                 (format "stopping %s: the best path so far follows" (dcml--run-title run))
                               (format "cancelling %s" (dcml--run-title run)))))))

(defun dcml-cancel ()
  "Cancel the running simulations, plans and analyses.
A plan stops and shows its best path so far; the others end."
  (interactive)
  (if (null dcml--running)
      (message "DCML: no simulation, plan or analysis is running")
    (mapc #'dcml--cancel-run dcml--running))
  (length dcml--running))

(defun dcml--finish (run)
  "Show RUN's answer: its result buffer (returned), or the server's message.
A failure signals a `user-error' when the command waited for it, else it is
a message."
  (let ((err (dcml--run-error run)))
    (cond ((null err) (dcml-show-result (dcml--run-answer run)))
          ((eql (car err) dcml--request-cancelled)
           (message "DCML: %s cancelled" (dcml--run-title run))
           nil)
          ((dcml--run-waiting run) (user-error "%s" (dcml--error-text (cadr err))))
          (t (message "%s" (propertize (dcml--error-text (cadr err)) 'face 'error)) nil))))

(defun dcml--wait (run)
  "Wait for RUN's answer and show it.
\\[keyboard-quit] cancels RUN (a plan answers with its best path); a second one
stops waiting, and the answer is shown when it comes."
  (let ((quits 0))
    (while (not (dcml--run-done run))
      (condition-case nil
          (accept-process-output nil 0.1)
        (quit
         (setq quits (1+ quits))
         (when (or (> quits 1) (null (dcml--run-id run)))
           (setf (dcml--run-waiting run) nil)
           (message "DCML: stopped waiting for %s; its answer is shown when it comes" (dcml--run-title run))
           (signal 'quit nil))
         (dcml--cancel-run run))))
    (dcml--finish run)))

(defun dcml--run-motion (command arguments)
  "Run the motion COMMAND with ARGUMENTS (a plist) on the model at point.
Its answer is shown by `dcml-show-result': waited for (and returned) when
`dcml-motion-wait' is t, else when it comes."
  (let* ((server (and (fboundp 'eglot-current-server) (eglot-current-server)))
         (model (or (plist-get arguments :model) (dcml--model-at-point)))
         (arguments (dcml--plist-without arguments :model :uri)))
    (unless server
      (user-error "The DCML language server is not connected (M-x eglot)"))
    (when (and (member command '("dcml.plan" "dcml.track")) (not (plist-get arguments :scenario)))
      (setq arguments (list :scenario (or (dcml--lens-scenario command model)
                                          (expand-file-name
                                           (read-file-name (format "DCML %s scenario: "
                                                                   (downcase (cdr (assoc command dcml-motion-commands))))
                                                           nil nil t))))))
    (let* ((title (format "%s %s" (cdr (assoc command dcml-motion-commands)) model))
           (run (dcml--run-create :server server :command command :title title :waiting dcml-motion-wait))
           (done (lambda ()
                   (setf (dcml--run-done run) t)
                   (setq dcml--running (delq run dcml--running))
                   (unless (dcml--run-waiting run)
                     (dcml--finish run)))))
      (setf (dcml--run-id run)
            (dcml--send server :workspace/executeCommand
                        (list :command command
                              :arguments (vector (append (eglot--TextDocumentIdentifier) (list :model model)
                                                         arguments)))
                        (lambda (answer) (setf (dcml--run-answer run) answer) (funcall done))
                        (lambda (err) (setf (dcml--run-error run) err) (funcall done))))
      (unless (dcml--run-done run)
        (push run dcml--running))
      (message "DCML: %s...%s" title
               (if dcml-motion-wait " (C-g stops it)" (substitute-command-keys " (\\[dcml-cancel] stops it)")))
      (if dcml-motion-wait
          (dcml--wait run)
        run))))

(defun dcml-show-result (answer)
  "Show a motion command's ANSWER: its summary in the buffer *DCML <title>*.
Its plot goes to an image buffer on a graphical frame that can show SVG;
elsewhere the plot's file name is in the summary."
  (let* ((title (or (cdr (assoc (plist-get answer :command) dcml-motion-commands)) "Result"))
         (files (dcml--plist-pairs (plist-get answer :files)))
         (plot (cdr (assoc "plot" files)))
         (buffer (get-buffer-create (format "*DCML %s*" title))))
    (with-current-buffer buffer
      (let ((inhibit-read-only t))
        (erase-buffer)
        (when (eq (plist-get answer :cancelled) t)
          (insert "(stopped early: the best result so far)\n"))
        (insert (plist-get answer :summary) "\n")
        (when files
          (insert "\nwritten:\n")
          (dolist (file files)
            (insert (format "  %s: %s\n" (car file) (cdr file)))))
        (goto-char (point-min))
        (special-mode)))
    (display-buffer buffer)
    (if (and plot (display-graphic-p) (image-type-available-p 'svg))
        ;; The buffer of an earlier run is reverted without asking (find-file-noselect would ask).
        (let ((image (or (get-file-buffer plot) (find-file-noselect plot))))
          (with-current-buffer image
            (revert-buffer t t)
            (unless (derived-mode-p 'image-mode) (image-mode)))
          (display-buffer image))
      (when plot (message "DCML: the plot is %s" plot)))
    buffer))

(defun dcml--plist-without (plist &rest keys)
  "PLIST without the pairs of KEYS."
  (let (kept)
    (while plist
      (unless (memq (car plist) keys)
        (setq kept (append kept (list (car plist) (cadr plist)))))
      (setq plist (cddr plist)))
    kept))

(defun dcml--run-lens-command (command argument)
  "Run the server's COMMAND with ARGUMENT (a code lens's plist); show its answer.
The one \"Generate...\" lens lists the targets the server offers in :targets
(its :target is only the first): one of them is asked for."
  (let* ((targets (append (plist-get argument :targets) nil))
         (model (plist-get argument :model))
         (target (if (cdr targets)
                     (dcml--read-target targets (if (equal command "dcml.preview")
                                                    "DCML: show the code for which target? "
                                                  "DCML: generate code for which target? "))
                   (plist-get argument :target))))
    (cond ((equal command "dcml.generate") (dcml-generate target model))
          ((equal command "dcml.preview") (dcml-preview target model))
          ((assoc command dcml-motion-commands) (dcml--run-motion command (dcml--plist-without argument :targets)))
          (t (dcml--execute command (dcml--plist-without argument :uri))))))

(defun dcml--model-line ()
  "The line (0-based) of the BEGIN of the model around point.
Else the first model's; nil for none."
  (save-excursion
    (end-of-line)
    (when (or (re-search-backward dcml--model-regexp nil t)
              (progn (goto-char (point-min)) (re-search-forward dcml--model-regexp nil t)))
      (1- (line-number-at-pos (match-beginning 0))))))

(defun dcml-lens ()
  "Run one of the server's code lenses of the model at point, chosen by its title.
Eglot shows no code lenses: this offers them (Simulate, Plan, Track,
Generate..., Show generated code).  \"Generate...\" then asks for one of the
targets the server offers (its `targets' setting).  Return the command's answer."
  (interactive)
  (let* ((server (and (fboundp 'eglot-current-server) (eglot-current-server)))
         (line (dcml--model-line))
         (choices nil))
    (unless server
      (user-error "The DCML language server is not connected (M-x eglot)"))
    (seq-doseq (lens (dcml--request server :textDocument/codeLens
                                    (list :textDocument (eglot--TextDocumentIdentifier))))
      (let* ((command (plist-get lens :command))
             (title (plist-get command :title)))
        (when (and command (not (member (plist-get command :command) '(nil "")))
                   (eql (plist-get (plist-get (plist-get lens :range) :start) :line) line)
                   (not (assoc title choices)))
          (push (cons title command) choices))))
    (unless choices
      (user-error "DCML: no code lens on this model (a model with errors has none)"))
    (setq choices (nreverse choices))
    (let* ((title (completing-read "DCML: " choices nil t nil nil (caar choices)))
           (command (cdr (assoc title choices)))
           (arguments (plist-get command :arguments)))
      (dcml--run-lens-command (plist-get command :command)
                              (and arguments (> (length arguments) 0) (aref arguments 0))))))

(defun dcml-simulate (&optional scenario)
  "Simulate the model at point with SCENARIO (a .toml file).
Without one, the scenario the server finds for the model: a .toml beside
the file or under scenarios/ whose [model] names it.
Shows the summary and the plot."
  (interactive (list (and current-prefix-arg (read-file-name "DCML scenario: " nil nil t))))
  (dcml--run-motion "dcml.simulate" (and scenario (list :scenario (expand-file-name scenario)))))

(defun dcml-plan (&optional scenario)
  "Plan a path for the model at point with SCENARIO.
SCENARIO is a .toml file with a [plan] table.
Without one, the scenario of the server's Plan lens, else one asked for."
  (interactive (list (and current-prefix-arg (read-file-name "DCML plan scenario: " nil nil t))))
  (dcml--run-motion "dcml.plan" (and scenario (list :scenario (expand-file-name scenario)))))

(defun dcml-track (&optional scenario)
  "Track the plan or schedule of SCENARIO with a time-varying LQR.
SCENARIO is a .toml file with a [track] table.
Without one, the scenario of the server's Track lens, else one asked for.
Shows the summary and the plot of the reference and the closed loop."
  (interactive (list (and current-prefix-arg (read-file-name "DCML track scenario: " nil nil t))))
  (dcml--run-motion "dcml.track" (and scenario (list :scenario (expand-file-name scenario)))))

(defun dcml-analyze (&optional at)
  "Analyse the control properties of the model at point.
AT, \"NAME=VALUE ...\", also linearizes it there (prefix argument: asked for)."
  (interactive (list (and current-prefix-arg (read-string "DCML linearize at (NAME=VALUE ...): "))))
  (let ((point (dcml--point-plist at)))
    (dcml--run-motion "dcml.analyze" (and point (list :at point)))))

(defun dcml-format-buffer ()
  "Format the buffer through the language server (eglot), as `dcml fmt' would."
  (interactive)
  (if (and (fboundp 'eglot-managed-p) (eglot-managed-p))
      (eglot-format-buffer)
    (user-error "The DCML language server is not connected (M-x eglot)")))

;;;###autoload
(define-derived-mode dcml-mode prog-mode "DCML"
  "Major mode for DCML motion models of mobile robots.

\\{dcml-mode-map}"
  :syntax-table dcml-mode-syntax-table
  :group 'dcml
  (setq-local comment-start "// ")
  (setq-local comment-end "")
  (setq-local comment-start-skip "\\(?://+\\|/\\*+\\)[ \t]*")
  (setq-local comment-end-skip "[ \t]*\\*+/")
  (setq-local comment-multi-line t)
  (setq-local font-lock-defaults
              '(dcml-font-lock-keywords nil nil nil nil
                                       (font-lock-syntactic-face-function . dcml--syntactic-face)))
  (setq-local indent-line-function #'dcml-indent-line)
  (setq-local indent-tabs-mode nil)
  (setq-local tab-width 4)
  (setq-local electric-indent-chars (append '(?\; ?\n) electric-indent-chars)))

;;;###autoload
(add-to-list 'auto-mode-alist '("\\.dcml\\'" . dcml-mode))

;;;###autoload
(defun dcml-eglot-contact (&optional _interactive)
  "Return eglot's contact: `dcml-eglot-server' and `dcml-lsp-command'.
Signal a clear error when its program is missing."
  (let ((program (car dcml-lsp-command)))
    (unless (and program (executable-find program))
      (user-error "DCML: the language server `%s' was not found; install it (%s) \
or set `dcml-lsp-command' to its full path" program dcml-lsp-install-hint))
    (if (and (fboundp 'cl-find-class) (cl-find-class 'dcml-eglot-server))
        (cons 'dcml-eglot-server dcml-lsp-command)
      dcml-lsp-command)))

(defun dcml--eglot-reports-progress-p ()
  "Non-nil when eglot shows $/progress itself (eglot 1.10 and later)."
  (boundp 'eglot-report-progress))

(defun dcml--define-eglot-server ()
  "Define `dcml-eglot-server', eglot's server class for dcml-lsp.
Where eglot shows no work-done progress (eglot 1.9, Emacs 28), it asks for
it and shows it in the mode line (`dcml-mode-line-progress'); elsewhere
eglot's own display is used."
  ;; Evaluated when eglot is loaded: eglot need not be there when this file is compiled.
  (eval
   '(progn
      (defclass dcml-eglot-server (eglot-lsp-server) ()
        :documentation "The DCML language server, dcml-lsp.")
      (cl-defmethod eglot-client-capabilities ((_server dcml-eglot-server))
        (let* ((capabilities (cl-call-next-method))
               (window (plist-get capabilities :window)))
          (if (plist-get window :workDoneProgress)
              capabilities
            (plist-put capabilities :window (plist-put (copy-sequence window) :workDoneProgress t)))))
      (cl-defmethod eglot-handle-request
        ((_server dcml-eglot-server) (_method (eql window/workDoneProgress/create)) &rest _params)
        (if (dcml--eglot-reports-progress-p) (cl-call-next-method) nil))
      (cl-defmethod eglot-handle-notification
        ((_server dcml-eglot-server) (_method (eql $/progress)) &key token value &allow-other-keys)
        (if (dcml--eglot-reports-progress-p)
            (cl-call-next-method)
          (dcml--progress-update token value))))
   t))

;;;###autoload
(defun dcml-eglot-register ()
  "Register `dcml-lsp' with eglot for `dcml-mode'.
Eglot reads `dcml-lsp-command' each time it connects."
  (when (and (boundp 'eglot-server-programs) (cl-find-class 'eglot-lsp-server)
             (not (cl-find-class 'dcml-eglot-server)))
    (dcml--define-eglot-server))
  (when (boundp 'eglot-server-programs)
    (setq eglot-server-programs
          (cons '(dcml-mode . dcml-eglot-contact)
                (assq-delete-all 'dcml-mode eglot-server-programs)))))

;;;###autoload
(with-eval-after-load 'eglot
  (dcml-eglot-register))

(provide 'dcml-mode)

;;; dcml-mode.el ends here
