// The shadelab report: the blocks come as JSON (sys.inputs.data), the images as files
// beside this one. Page layout of GOST 7.32-2017: A4, margins left 30 mm, right 15 mm,
// top and bottom 20 mm, page numbers at the bottom centre, 1.25 cm paragraph indent.
#let data = json(bytes(sys.inputs.data))
#let t = data.strings

#set document(title: data.title, author: "shadelab", date: none)
#set page(paper: "a4", margin: (left: 30mm, right: 15mm, top: 20mm, bottom: 20mm),
          numbering: "1", number-align: center + bottom)
#set text(font: "Libertinus Serif", size: 12pt, lang: data.lang, hyphenate: true,
          top-edge: "ascender", bottom-edge: "descender", overhang: false)  // glyph boxes inside the text area
#set par(justify: true, first-line-indent: (amount: 1.25cm, all: true), leading: 0.45em, spacing: 0.9em)
#show raw: set text(font: "DejaVu Sans Mono", size: 7pt)
#show raw.where(block: true): set par(justify: false)
// A formula's line is as tall as what it draws (a fraction, a big parenthesis), so one at
// the top of a page stays inside the top margin (the "ascender" edge of the text would not).
#show math.equation: set text(font: "New Computer Modern Math", top-edge: "bounds", bottom-edge: "bounds")
#set heading(numbering: "1.1")
#show heading: set block(above: 1.4em, below: 0.8em)
#show heading.where(level: 1): set text(size: 14pt)
#show heading.where(level: 2): set text(size: 12.5pt)
#set figure(numbering: "1")
#set figure.caption(separator: [ — ])
#show figure.where(kind: table): set figure.caption(position: top)
#show figure.where(kind: table): set align(left)
#show figure.where(kind: table): set block(breakable: true)
#show figure.caption.where(kind: table): it => block(sticky: true, it)  // never alone at a page's foot
#set table(stroke: 0.5pt + luma(150), inset: (x: 4pt, y: 3pt))
#show table: set text(size: 9pt)
#show table: set par(justify: false, first-line-indent: 0pt)

#let inline(segments) = segments.map(s => if s.code { raw(s.text) } else { s.text }).join()

// The title page (GOST 7.32-2017, 5.1): the organisation at the top, the document and its
// topic in the middle, the signatures below, the city and year at the foot. It is page 1,
// counted but not numbered. Placeholders (fields not given) in grey italics.
#let tline(parts) = parts.map(p => if p.placeholder { text(fill: luma(110), style: "italic", p.text) } else { p.text }).join()
#let titlepage(b) = page(numbering: none, {
  set par(justify: false, first-line-indent: 0pt, leading: 0.6em)
  align(center, { for l in b.top { block(above: 0.4em, below: 0.4em, tline(l)) } })
  v(1fr)
  align(center, {
    block(below: 0.6em, text(size: 16pt, weight: "bold", tline(b.middle.at(0))))
    for l in b.middle.slice(1) { block(above: 0.4em, below: 0.4em, tline(l)) }
    block(above: 1.2em, below: 1.2em, text(size: 14pt, weight: "bold", hyphenate: false, tline(b.topic)))
    block(tline(b.variant))
  })
  v(1fr)
  grid(columns: (1fr, 4cm, auto), column-gutter: 8pt, row-gutter: 14pt,
    ..b.signatures.map(row => (
      tline(row.at(0)) + if row.at(1).len() > 0 { linebreak() + tline(row.at(1)) },
      align(bottom, box(width: 100%, stroke: (bottom: 0.5pt), height: 1.2em) + align(center, text(size: 8pt, t.signature))),
      align(bottom, tline(row.at(2))),
    )).flatten())
  v(1fr)
  align(center, tline(b.foot))
})

// A block equation, scaled down to the line where it is wider (it could not break).
#let fitted(body) = layout(size => {
  let m = measure(body)
  let shown = if m.width > size.width { scale(size.width / m.width * 100%, reflow: true, body) } else { body }
  block(width: 100%, above: 0.9em, below: 0.5em, inset: (top: 1pt), align(center, shown))
})

#let images(b) = {
  let pic(name) = image(name + ".png", width: 100%)
  if b.row_labels.len() > 0 {
    let cells = ([],) + b.column_labels.map(c => align(center, text(size: 9pt, c)))
    for (r, row) in b.row_labels.enumerate() {
      cells.push(align(horizon, par(justify: false, first-line-indent: 0pt, text(size: 9pt, row))))
      for name in b.images.slice(r * b.columns, (r + 1) * b.columns) { cells.push(pic(name.at(0))) }
    }
    grid(columns: (2.4cm,) + (1fr,) * b.columns, gutter: 3pt, ..cells)
  } else {
    grid(columns: (1fr,) * b.columns, gutter: 6pt,
      ..b.images.map(im => {
        pic(im.at(0))
        if im.at(1) != "" { align(center, text(size: 9pt, im.at(1))) }
      }))
  }
}

#for b in data.blocks {
  if b.kind == "titlepage" {
    titlepage(b)
  } else if b.kind == "title" {
    align(center, block(below: 1.5em, text(size: 16pt, weight: "bold", hyphenate: false, b.text)))
  } else if b.kind == "subtitle" {
    align(center, block(below: 2em, text(size: 11pt, b.text)))
    outline(title: t.contents, depth: 2)
    pagebreak()
  } else if b.kind == "heading" {
    heading(level: b.level, b.text)
  } else if b.kind == "para" {
    par(inline(b.segments))
  } else if b.kind == "code" {
    block(width: 100%, fill: luma(246), inset: 5pt, radius: 2pt, raw(b.text, block: true))
  } else if b.kind == "table" {
    // a short table moves whole (with its caption) to the next page; a long one breaks
    show figure: set block(breakable: b.rows.len() > 16)
    figure(kind: table, supplement: t.table, caption: b.caption,
      table(columns: b.widths.map(w => w * 1fr), table.header(..b.header.map(h => strong(inline(h)))),
            ..b.rows.map(r => r.map(c => inline(c))).join()))
  } else if b.kind == "figure" {
    figure(kind: image, supplement: t.figure, caption: b.caption, block(width: b.width * 100%, images(b)))
  } else if b.kind == "math" {
    block(above: 1.2em, below: 0.4em, sticky: true, strong(b.title))  // never alone at a page's foot
    for eq in b.equations {
      block(breakable: false, {
        fitted(math.equation(block: false, math.display(eval(eq.at(1), mode: "math"))))
        if eq.at(2) != "" { align(center, block(text(size: 9.5pt, fill: luma(80), eq.at(2)))) }
      })
    }
  } else if b.kind == "attachment" {
    pdf.attach(b.name, read(b.name, encoding: none), mime-type: "application/json", description: b.label)
    if not b.quiet { par(first-line-indent: 0pt, raw(b.name) + [ — ] + b.label) }
  }
}
