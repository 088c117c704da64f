"""Every word of the report, one table per language (``EN``, ``RU``: the same keys), and
how numbers are written in each (Russian: decimal comma, as GOST 8.417 and Russian
typography write it). Terminology follows the lab's own report (the seed): модель Фонга,
модель Блинна-Фонга, модель Кука-Торренса, нормаль, вектор полупути, ламбертово отражение."""
from __future__ import annotations

import math

__all__ = ["strings", "LANGS", "EN", "RU", "Strings"]

LANGS = ("en", "ru")
MINUS = "\u2212"

EN = {
    "title": "Laboratory report: foundations of photorealistic images",
    "subtitle": "Made by shadelab {version} from {scene}",
    "scene_default": "the default scene",
    "untitled": "untitled",
    "contents": "Contents",
    # The title page (titlepage.py)
    "title_department": "Department of",
    "title_kind": "REPORT",
    "title_lab": "on laboratory work No.",
    "title_course": "in the course “",
    "title_course_close": "”",
    "title_course_default": "Computer graphics",
    "title_topic": "FOUNDATIONS OF PHOTOREALISTIC IMAGES",
    "title_variant": "Variant",
    "title_done": "Done by:",
    "title_student": "student of group",
    "title_checked": "Checked by:",
    "title_signature": "signature, date",
    "title_placeholder_ministry": "[ministry]",
    "title_placeholder_university": "[university]",
    "title_placeholder_department": "[department]",
    "title_placeholder_course": "[course]",
    "title_placeholder_lab": "[number]",
    "title_placeholder_variant": "[variant]",
    "title_placeholder_student": "[student's name]",
    "title_placeholder_group": "[group]",
    "title_placeholder_teacher": "[teacher's name]",
    "title_placeholder_city": "[city]",
    "title_placeholder_year": "[year]",
    # 1. The task
    "task": "The task",
    "goal_heading": "Goal",
    "goal": ("Approximate the given body by a convex polyhedron with an accuracy the user sets, with no visible "
             "seams on the surface; give the object three rotational degrees of freedom; remove hidden lines "
             "and surfaces; implement a simple shading model for one light source, and let the user move the "
             "light and change the lighting parameters."),
    "body_heading": "The body and its parameters",
    "body_text": ("A right elliptic cone with the base (x/a)² + (y/b)² ≤ 1 in the plane z = 0 and the apex "
                  "(0, 0, h), cut by the plane A·x + B·y + C·z + D = 0; the part holding the base is kept."),
    "body_text_other": "The body: {description}.",
    "body_kind": "body",
    "body_angle": "sector angle (deg)",
    "body_sides": "sides of the base polygon",
    "body_cut": "cutting height z",
    "body_planes": "further cutting planes [[A, B, C, D], …]",
    "body_file": "mesh file",
    "body_a": "semi-axis a (along x)",
    "body_b": "semi-axis b (along y)",
    "body_height": "height h of the apex",
    "body_plane": "cutting plane [A, B, C, D]",
    "accuracy_heading": "Accuracy and its certificate",
    "accuracy_tolerance": ("Accuracy asked: the polyhedron's surface may be at most ε = {value} from the true "
                           "surface, in both directions."),
    "accuracy_segments": "Accuracy asked: {value} segments uniform in the parametric angle (no tolerance).",
    "certificate_text": ("The certificate is what `shadelab info --json` reports: max_deviation is a proved "
                         "upper bound on the two-sided distance between the two surfaces; the exact volume and "
                         "area are computed from the true body."),
    "quantity": "quantity",
    "value": "value",
    "check": "check",
    "info_segments": "segments n",
    "info_vertices": "vertices (2n)",
    "info_render_vertices": "vertices as drawn (4n)",
    "info_edges": "edges (3n)",
    "info_faces": "faces (n + 2)",
    "info_triangles": "triangles drawn (4n − 4)",
    "info_tolerance": "tolerance ε asked",
    "info_max_deviation": "certified max_deviation",
    "info_volume": "volume of the polyhedron",
    "info_area": "area of the polyhedron",
    "info_watertight": "watertight",
    "info_convex": "convex",
    "info_euler_characteristic": "Euler characteristic V − E + F",
    "info_true_volume": "exact volume of the body",
    "info_true_area": "exact area of the body",
    "check_deviation": "max_deviation ≤ ε",
    "check_volume": "volume ≤ exact (inscribed)",
    "check_area": "area ≤ exact (inscribed, convex)",
    "check_euler": "V − E + F = 2",
    "yes": "yes",
    "no": "no",
    "none": "—",
    "scene_file_heading": "The scene file",
    "scene_file_file": "The scene file {path}, as given:",
    "scene_file_default": "The default scene, as `shadelab scene` prints it:",
    "scene_file_effective": "The scene reported ({path} with the --set assignments), as `shadelab scene` prints it:",
    "scene_file_edited": ("The scene reported ({path} as edited in the viewer), as `shadelab scene` prints it; "
                          "saved as scene.toml it gives the commands below:"),
    # 2. The theory
    "theory": "The theory as implemented",
    "theory_intro": ("The colour of a surface point lit by one point light is the sum of three components: "
                     "ambient light, diffuse reflection (Lambertian) and the specular highlight. All vectors "
                     "are unit vectors at the point: N the normal, L towards the light, V towards the viewer, "
                     "H the half vector, R the mirror reflection of L about N. The four models differ only in "
                     "the specular factor S; each formula below is the one the shader computes (the same "
                     "trees are evaluated against the renderer's kernel in the tests), first in symbols, then "
                     "with this scene's values."),
    "vectors_heading": "The vectors",
    "half_note": "the half vector: the orientation of the facet that mirrors L into V",
    "reflect_note": "the reflection vector (Phong's model)",
    "colour_note": "linear colour, before tone mapping and clamping; per channel (RGB)",
    "zero_if_nl": "S = 0 where N·L ≤ 0",
    "zero_if_nh": "D = 0 where N·H ≤ 0; m = max(roughness, 0.001)",
    "zero_if_nh_exp": "D = 0 where N·H ≤ 0 or the exponent is below −87; m = max(roughness, 0.001)",
    "zero_if_nl_nv": "S = 0 where N·L ≤ 0 or N·V ≤ 0; at most 10³⁰",
    "lambert_note": "no specular term: Lambertian reflection only",
    "smith_note": "Smith's separable shadowing-masking, G₁ of the light and of the view",
    "smith_beckmann_note": "for a < 1.6, else G₁ = 1 (Walter et al. 2007, eq. 27)",
    "chosen": "the scene's model",
    "other_model": "one of the other three",
    "with_values": "with the scene's values",
    "parameters_heading": "The parameters",
    "param_ka": "ambient reflectance k_a (RGB)",
    "param_kd": "diffuse reflectance k_d (RGB)",
    "param_ks": "specular reflectance k_s (RGB)",
    "param_ia": "light: ambient intensity I_a",
    "param_id": "light: diffuse intensity I_d",
    "param_is": "light: specular intensity I_s",
    "param_position": "light position (world)",
    "param_shininess": "Phong's exponent a (shininess)",
    "param_blinn_shininess": "Blinn-Phong's exponent b (the lab's (H·N)^b)",
    "param_roughness": "roughness m (Cook-Torrance)",
    "param_f0": "Fresnel reflectance at normal incidence F₀",
    "param_distribution": "D term",
    "param_geometry": "G term",
    "param_fresnel": "F term",
    "param_normalization": "normalisation",
    "interp_heading": "Interpolation",
    "interp_text": ("Flat shading lights each polygon once, at its centroid with its plane's normal; Gouraud "
                    "shading lights the vertices and interpolates the colours; Phong shading interpolates the "
                    "normal and the position and lights every pixel."),
    # 3. The result
    "result": "The result",
    "modes_heading": "Wireframe, hidden lines removed, shaded",
    "grid_heading": "Four models × three interpolations",
    "grid_caption": "Each frame {w} × {h} pixels; rows: the model, columns: the interpolation.",
    "terms_heading": "Term views with their legends",
    "terms_caption": "False colour of one term per pixel (render.show), the legend burnt in at the top right.",
    "lobe_heading": "The specular lobe",
    "lobe_caption": ("S in the plane of incidence for the light at θ_L = {theta_l}° (plot lobe --models all); "
                     "the table lists each curve's peak and S in the mirror direction."),
    "lobe_peak": "largest S",
    "lobe_peak_at": "at θ_V (deg)",
    "lobe_mirror": "S at θ_V = θ_L",
    "curve": "curve",
    "albedo_heading": "Directional albedo (white furnace)",
    "albedo_caption": ("A(θ_V) = (1/π)∫ S dω_L over the hemisphere (plot albedo --models all); A ≤ 1 means the "
                       "specular term never returns more light than it receives."),
    "compare_heading": "Phong against Blinn-Phong",
    "compare_caption": "A: the scene under the Phong model; B: the same under the Blinn-Phong model; their difference.",
    "compare_psnr": "PSNR (dB)",
    "compare_max_diff": "largest difference (levels)",
    "compare_mean_diff": "mean difference (levels)",
    "compare_delta_e_mean": "mean CIEDE2000",
    "compare_delta_e_max": "largest CIEDE2000",
    "compare_flip_mean": "mean FLIP error",
    "compare_pixels_differing": "pixels that differ",
    "compare_identical": "identical images",
    "probe_heading": "The probe",
    "probe_caption": "The probed pixels, numbered as in the table (X from the left, Y from the top).",
    "probe_reason_highlight": "the highlight's peak",
    "probe_reason_grazing": "a grazing pixel",
    "probe_reason_cap": "a pixel of the cut cap",
    "probe_reason_given": "given",
    "probe_miss": "off the body",
    "probe_key": "value",
    # 4. Reproducibility
    "repro": "Reproducibility",
    "repro_versions": "Versions",
    "repro_command": "The command that made this report",
    "repro_numbers": "The commands that give the same numbers",
    "repro_frame": "The frame record",
    "repro_frame_text": ("What the scene's frame was made of (`shadelab render --frame-json`): with these "
                         "matrices, the mesh and the material any renderer can redraw it. The whole record, "
                         "mesh included, is attached as frame.json."),
    "repro_frame_attach": "frame.json (the whole record)",
    "repro_mesh": "mesh: {positions} vertices, {triangles} triangles, {polygons} polygons",
    "figure": "Figure",
    "table": "Table",
    "repro_records": "The frame record of every picture",
    "repro_records_text": ("Each picture's own frame record, attached (download a file's name): the frame "
                           "`shadelab render` draws with the scene's keys changed as listed, and records "
                           "with --frame-json; the record redraws the picture."),
    "repro_picture": "picture",
    "repro_keys": "keys changed (--set)",
    "repro_file": "frame record",
    "repro_scene_picture": "the scene",
    "repro_probe_picture": "the probed pixels (marks over the scene)",
    "repro_compare_picture": "comparison, {side}",
    "page": "page",
    # figures
    "mirror": "mirror",
    "lobe_polar_title": "polar: radius S, view angle θ_V",
    "lobe_xlabel": "signed view angle θ_V (deg; mirror direction at +θ_L)",
    "lobe_suptitle": "specular factor S in the plane of incidence, light at θ_L = {theta_l}°",
    "albedo_xlabel": "view angle θ_V (deg from the normal)",
    "albedo_ylabel": "albedo A(θ_V)",
    "albedo_suptitle": "directional albedo of the specular term (white furnace)",
    "albedo_limit": "A = 1: returns all it receives",
    "off_top": "off the top: {rest}",
    "compare_a": "A: Phong",
    "compare_b": "B: Blinn-Phong",
    "compare_diff_title": "difference |A − B|",
    "compare_bar": "|A − B| in levels (largest of R, G, B)",
    "deg": "deg",
}

MODEL_EN = {"lambert": "Lambertian reflection", "phong": "the Phong model", "blinn_phong": "the Blinn-Phong model",
            "blinn_phong/b=4a": "Blinn-Phong, b = 4a",
            "cook_torrance": "the Cook-Torrance model", "cook_torrance/physical": "Cook-Torrance, physical"}
MODEL_RU = {"lambert": "ламбертово отражение", "phong": "модель Фонга", "blinn_phong": "модель Блинна-Фонга",
            "blinn_phong/b=4a": "Блинн-Фонг, b = 4a",
            "cook_torrance": "модель Кука-Торренса", "cook_torrance/physical": "Кук-Торренс, физическая нормировка"}

RU = {
    "title": "Отчёт по лабораторной работе: основы построения фотореалистичных изображений",
    "subtitle": "Составлен программой shadelab {version} по сцене: {scene}",
    "scene_default": "сцена по умолчанию",
    "untitled": "без имени",
    "contents": "Содержание",
    # Титульный лист (titlepage.py)
    "title_department": "Кафедра",
    "title_kind": "ОТЧЁТ",
    "title_lab": "о лабораторной работе №",
    "title_course": "по курсу «",
    "title_course_close": "»",
    "title_course_default": "Компьютерная графика",
    "title_topic": "ОСНОВЫ ПОСТРОЕНИЯ ФОТОРЕАЛИСТИЧНЫХ ИЗОБРАЖЕНИЙ",
    "title_variant": "Вариант",
    "title_done": "Выполнил:",
    "title_student": "студент группы",
    "title_checked": "Проверил:",
    "title_signature": "подпись, дата",
    "title_placeholder_ministry": "[министерство]",
    "title_placeholder_university": "[университет]",
    "title_placeholder_department": "[кафедра]",
    "title_placeholder_course": "[курс]",
    "title_placeholder_lab": "[номер]",
    "title_placeholder_variant": "[вариант]",
    "title_placeholder_student": "[Фамилия И. О. студента]",
    "title_placeholder_group": "[группа]",
    "title_placeholder_teacher": "[Фамилия И. О. преподавателя]",
    "title_placeholder_city": "[город]",
    "title_placeholder_year": "[год]",
    "task": "Задание",
    "goal_heading": "Цель работы",
    "goal": ("Аппроксимировать заданное тело выпуклым многогранником. Точность аппроксимации задаётся "
             "пользователем. Недопустимы видимые на поверхности швы. Объект должен иметь три степени свободы "
             "вращения. Обеспечить удаление невидимых линий и поверхностей. Реализовать простую модель "
             "закраски для случая одного источника света. Дать возможность изменять положение источника "
             "света и параметры освещения."),
    "body_heading": "Тело и его параметры",
    "body_text": ("Прямой эллиптический конус с основанием (x/a)² + (y/b)² ≤ 1 в плоскости z = 0 и вершиной "
                  "(0, 0, h), усечённый плоскостью A·x + B·y + C·z + D = 0; сохраняется часть, содержащая "
                  "основание."),
    "body_text_other": "Тело: {description}.",
    "body_kind": "тело",
    "body_angle": "угол сектора (град)",
    "body_sides": "число сторон основания",
    "body_cut": "высота сечения z",
    "body_planes": "дополнительные секущие плоскости [[A, B, C, D], …]",
    "body_file": "файл сетки",
    "body_a": "полуось a (вдоль x)",
    "body_b": "полуось b (вдоль y)",
    "body_height": "высота вершины h",
    "body_plane": "секущая плоскость [A, B, C, D]",
    "accuracy_heading": "Точность аппроксимации и её гарантия",
    "accuracy_tolerance": ("Заданная точность: поверхность многогранника отстоит от поверхности тела не более "
                           "чем на ε = {value} в обе стороны."),
    "accuracy_segments": "Задано число сегментов: {value}, равномерно по параметрическому углу (без допуска).",
    "certificate_text": ("Гарантия — это то, что выдаёт `shadelab info --json`: max_deviation — доказанная "
                         "верхняя оценка двустороннего расстояния между поверхностями; точные объём и площадь "
                         "вычислены для самого тела."),
    "quantity": "величина",
    "value": "значение",
    "check": "проверка",
    "info_segments": "число сегментов n",
    "info_vertices": "вершины (2n)",
    "info_render_vertices": "вершины при отрисовке (4n)",
    "info_edges": "рёбра (3n)",
    "info_faces": "грани (n + 2)",
    "info_triangles": "треугольники при отрисовке (4n − 4)",
    "info_tolerance": "заданная точность ε",
    "info_max_deviation": "гарантированное отклонение max_deviation",
    "info_volume": "объём многогранника",
    "info_area": "площадь поверхности многогранника",
    "info_watertight": "замкнутость",
    "info_convex": "выпуклость",
    "info_euler_characteristic": "эйлерова характеристика V − E + F",
    "info_true_volume": "точный объём тела",
    "info_true_area": "точная площадь поверхности тела",
    "check_deviation": "max_deviation ≤ ε",
    "check_volume": "объём ≤ точного (вписанный многогранник)",
    "check_area": "площадь ≤ точной (вписанный выпуклый многогранник)",
    "check_euler": "V − E + F = 2",
    "yes": "да",
    "no": "нет",
    "none": "—",
    "scene_file_heading": "Файл сцены",
    "scene_file_file": "Файл сцены {path} в том виде, в каком он задан:",
    "scene_file_default": "Сцена по умолчанию в том виде, в каком её выводит `shadelab scene`:",
    "scene_file_effective": "Сцена отчёта ({path} с присваиваниями --set) в том виде, в каком её выводит `shadelab scene`:",
    "scene_file_edited": ("Сцена отчёта ({path} с изменениями в окне программы) в том виде, в каком её выводит "
                          "`shadelab scene`; сохранённая как scene.toml, она даёт команды ниже:"),
    "theory": "Теоретическая часть (как реализовано)",
    "theory_intro": ("Освещённость точки поверхности, освещаемой одним точечным источником, складывается из "
                     "трёх составляющих: фонового освещения, рассеянного света (ламбертово отражение) и "
                     "зеркальной (бликовой) составляющей. Все векторы в точке единичные: N — нормаль, L — "
                     "вектор на источник света, V — вектор на наблюдателя, H — вектор полупути, R — вектор L, "
                     "отражённый относительно N. Четыре модели различаются только зеркальным множителем S; "
                     "каждая формула ниже — та, которую вычисляет шейдер (в тестах эти же формулы вычисляются "
                     "и сравниваются с ядром рендерера): сначала в символах, затем со значениями этой сцены."),
    "vectors_heading": "Векторы",
    "half_note": "вектор полупути: ориентация площадки, отражающей L в V",
    "reflect_note": "отражённый вектор (модель Фонга)",
    "colour_note": "линейный цвет до тональной компрессии и отсечения; для каждого канала (RGB)",
    "zero_if_nl": "S = 0 при N·L ≤ 0",
    "zero_if_nh": "D = 0 при N·H ≤ 0; m = max(шероховатость, 0,001)",
    "zero_if_nh_exp": "D = 0 при N·H ≤ 0 или показателе экспоненты меньше −87; m = max(шероховатость, 0,001)",
    "zero_if_nl_nv": "S = 0 при N·L ≤ 0 или N·V ≤ 0; не более 10³⁰",
    "lambert_note": "зеркальной составляющей нет: только ламбертово отражение",
    "smith_note": "разделимое затенение по Смиту: G₁ для источника и для наблюдателя",
    "smith_beckmann_note": "при a < 1,6, иначе G₁ = 1 (Walter et al. 2007, формула 27)",
    "chosen": "модель сцены",
    "other_model": "одна из трёх других",
    "with_values": "со значениями сцены",
    "parameters_heading": "Параметры",
    "param_ka": "коэффициент фонового отражения k_a (RGB)",
    "param_kd": "коэффициент диффузного отражения k_d (RGB)",
    "param_ks": "коэффициент зеркального отражения k_s (RGB)",
    "param_ia": "источник: фоновая интенсивность I_a",
    "param_id": "источник: диффузная интенсивность I_d",
    "param_is": "источник: зеркальная интенсивность I_s",
    "param_position": "положение источника (мировые координаты)",
    "param_shininess": "показатель блеска a (модель Фонга)",
    "param_blinn_shininess": "показатель b (модель Блинна-Фонга, (H·N)^b)",
    "param_roughness": "шероховатость m (модель Кука-Торренса)",
    "param_f0": "коэффициент Френеля при нормальном падении F₀",
    "param_distribution": "член D",
    "param_geometry": "член G",
    "param_fresnel": "член F",
    "param_normalization": "нормировка",
    "interp_heading": "Интерполяция",
    "interp_text": ("Плоская закраска освещает каждый многоугольник один раз — в его центре, с нормалью его "
                    "плоскости; закраска Гуро освещает вершины и интерполирует цвета; закраска Фонга "
                    "интерполирует нормаль и положение и освещает каждый пиксель."),
    "result": "Результат",
    "modes_heading": "Каркас, удаление невидимых линий, закраска",
    "grid_heading": "Четыре модели × три способа интерполяции",
    "grid_caption": "Каждый кадр {w} × {h} пикселей; строки — модель освещения, столбцы — интерполяция.",
    "terms_heading": "Составляющие в ложных цветах с легендами",
    "terms_caption": "Одна составляющая на пиксель в ложных цветах (render.show), легенда — в правом верхнем углу.",
    "lobe_heading": "Лепесток зеркального отражения",
    "lobe_caption": ("S в плоскости падения при источнике под углом θ_L = {theta_l}° (plot lobe --models all); "
                     "в таблице — максимум каждой кривой и S в зеркальном направлении."),
    "lobe_peak": "наибольшее S",
    "lobe_peak_at": "при θ_V (град)",
    "lobe_mirror": "S при θ_V = θ_L",
    "curve": "кривая",
    "albedo_heading": "Направленное альбедо (тест «белой печи»)",
    "albedo_caption": ("A(θ_V) = (1/π)∫ S dω_L по полусфере (plot albedo --models all); A ≤ 1 означает, что "
                       "зеркальная составляющая не возвращает больше света, чем получает."),
    "compare_heading": "Модель Фонга и модель Блинна-Фонга",
    "compare_caption": "A — сцена по модели Фонга; B — та же сцена по модели Блинна-Фонга; их разность.",
    "compare_psnr": "PSNR (дБ)",
    "compare_max_diff": "наибольшая разность (уровни)",
    "compare_mean_diff": "средняя разность (уровни)",
    "compare_delta_e_mean": "среднее CIEDE2000",
    "compare_delta_e_max": "наибольшее CIEDE2000",
    "compare_flip_mean": "средняя ошибка FLIP",
    "compare_pixels_differing": "различающиеся пиксели",
    "compare_identical": "изображения совпадают",
    "probe_heading": "Зонд: значения в пикселях",
    "probe_caption": "Исследуемые пиксели, пронумерованные как в таблице (X слева, Y сверху).",
    "probe_reason_highlight": "максимум блика",
    "probe_reason_grazing": "пиксель при скользящем взгляде",
    "probe_reason_cap": "пиксель на срезе",
    "probe_reason_given": "задан",
    "probe_miss": "вне тела",
    "probe_key": "значение",
    "repro": "Воспроизводимость",
    "repro_versions": "Версии",
    "repro_command": "Команда, составившая этот отчёт",
    "repro_numbers": "Команды, дающие те же числа",
    "repro_frame": "Запись кадра",
    "repro_frame_text": ("Из чего составлен кадр сцены (`shadelab render --frame-json`): по этим матрицам, "
                         "сетке и материалу кадр может перерисовать любой рендерер. Полная запись вместе с "
                         "сеткой приложена как frame.json."),
    "repro_frame_attach": "frame.json (полная запись)",
    "repro_mesh": "сетка: вершин {positions}, треугольников {triangles}, многоугольников {polygons}",
    "figure": "Рисунок",
    "table": "Таблица",
    "repro_records": "Записи кадров всех изображений",
    "repro_records_text": ("Запись кадра каждого изображения приложена к отчёту (скачать — по имени файла): "
                           "это кадр, который `shadelab render` рисует при изменённых, как указано, ключах "
                           "сцены и записывает с --frame-json; по записи изображение рисуется заново."),
    "repro_picture": "изображение",
    "repro_keys": "изменённые ключи (--set)",
    "repro_file": "запись кадра",
    "repro_scene_picture": "сцена",
    "repro_probe_picture": "исследуемые пиксели (метки поверх сцены)",
    "repro_compare_picture": "сравнение, {side}",
    "page": "страница",
    "mirror": "зеркально",
    "lobe_polar_title": "полярный график: радиус S, угол наблюдения θ_V",
    "lobe_xlabel": "угол наблюдения θ_V со знаком (град; зеркально при +θ_L)",
    "lobe_suptitle": "зеркальный множитель S в плоскости падения, источник при θ_L = {theta_l}°",
    "albedo_xlabel": "угол наблюдения θ_V (град от нормали)",
    "albedo_ylabel": "альбедо A(θ_V)",
    "albedo_suptitle": "направленное альбедо зеркальной составляющей («белая печь»)",
    "albedo_limit": "A = 1: возвращает всё полученное",
    "off_top": "выше края: {rest}",
    "compare_a": "A: модель Фонга",
    "compare_b": "B: модель Блинна-Фонга",
    "compare_diff_title": "разность |A − B|",
    "compare_bar": "|A − B| в уровнях (наибольшая по R, G, B)",
    "deg": "град",
}

# Mode, interpolation and term names.
NAMES_EN = {"wireframe": "wireframe", "hidden_line": "hidden lines removed", "shaded": "shaded",
            "flat": "flat", "gouraud": "Gouraud", "phong": "Phong",
            "D": "D: microfacet distribution", "F": "F: Fresnel reflectance", "G": "G: shadowing-masking",
            "n_dot_l": "N·L: cosine of incidence",
            "beckmann": "Beckmann", "ggx": "GGX (Trowbridge-Reitz)", "v_cavity": "V-cavity (Cook-Torrance)",
            "smith": "Smith", "schlick": "Schlick, with N·V", "schlick_vh": "Schlick, with V·H",
            "simple": "1 / (1 + N·V)", "text": "the lab's (FGD / (N·V)(N·L))",
            "physical": "physical (πFGD / 4 N·V)"}
NAMES_RU = {"wireframe": "каркас", "hidden_line": "удаление невидимых линий", "shaded": "закраска",
            "flat": "плоская", "gouraud": "Гуро", "phong": "Фонга",
            "D": "D: распределение микрограней", "F": "F: коэффициент Френеля",
            "G": "G: геометрическое ослабление (самозатенение)", "n_dot_l": "N·L: косинус угла падения",
            "beckmann": "Бекмана", "ggx": "GGX (Троубриджа-Рейца)", "v_cavity": "V-впадины (Кука-Торренса)",
            "smith": "Смита", "schlick": "Шлика, по N·V", "schlick_vh": "Шлика, по V·H",
            "simple": "1 / (1 + N·V)", "text": "как в методичке (FGD / (N·V)(N·L))",
            "physical": "физическая (πFGD / 4 N·V)"}

# What each probe key is, shown beside the key's name.
PROBE_EN = {"pixel": "pixel (X, Y)", "hit": "on the body", "triangle": "triangle", "polygon": "polygon",
            "depth": "depth", "position": "point (world)", "normal": "normal N", "L": "to the light L",
            "V": "to the viewer V", "H": "half vector H", "n_dot_l": "N·L", "n_dot_v": "N·V", "n_dot_h": "N·H",
            "v_dot_h": "V·H", "D": "D", "F": "F", "G": "G", "S": "S", "ambient": "ambient",
            "diffuse": "diffuse", "specular": "specular", "colour": "colour (linear)", "R": "reflection R",
            "theta_l": "θ_L (deg)", "theta_v": "θ_V (deg)", "theta_h": "θ_H (deg)", "theta_d": "θ_D (deg)",
            "colour_8bit": "the image's pixel"}
PROBE_RU = {"pixel": "пиксель (X, Y)", "hit": "на теле", "triangle": "треугольник", "polygon": "многоугольник",
            "depth": "глубина", "position": "точка (мировые)", "normal": "нормаль N", "L": "на источник L",
            "V": "на наблюдателя V", "H": "вектор полупути H", "n_dot_l": "N·L", "n_dot_v": "N·V",
            "n_dot_h": "N·H", "v_dot_h": "V·H", "D": "D", "F": "F", "G": "G", "S": "S",
            "ambient": "фоновая", "diffuse": "рассеянная", "specular": "зеркальная",
            "colour": "цвет (линейный)", "R": "отражённый R", "theta_l": "θ_L (град)", "theta_v": "θ_V (град)",
            "theta_h": "θ_H (град)", "theta_d": "θ_D (град)", "colour_8bit": "пиксель изображения"}


# The bodies (geometry/bodies.KINDS): their names, and in Russian their descriptions too.
KIND_NAMES_EN = {"truncated_elliptic_cone": "truncated right elliptic cone", "cone": "right elliptic cone",
                 "cone_sector": "sector of an elliptic cone", "cylinder": "right elliptic cylinder",
                 "cylinder_sector": "sector of an elliptic cylinder", "prism": "right prism", "pyramid": "pyramid",
                 "ellipsoid": "ellipsoid", "spherical_segment": "spherical segment",
                 "ellipsoid_segment": "segment of an ellipsoid", "paraboloid_segment": "segment of a paraboloid",
                 "truncated_hyperboloid": "truncated hyperboloid", "torus_hull": "convex hull of a torus",
                 "polyhedron": "convex polyhedron",
                 "mesh": "mesh from a file"}
KIND_NAMES_RU = {"truncated_elliptic_cone": "прямой усечённый эллиптический конус", "cone": "прямой эллиптический конус",
                 "cone_sector": "сектор эллиптического конуса", "cylinder": "прямой эллиптический цилиндр",
                 "cylinder_sector": "сектор эллиптического цилиндра", "prism": "прямая призма",
                 "pyramid": "пирамида", "ellipsoid": "эллипсоид", "spherical_segment": "шаровой сегмент",
                 "ellipsoid_segment": "сегмент эллипсоида", "paraboloid_segment": "сегмент параболоида",
                 "truncated_hyperboloid": "усечённый гиперболоид", "torus_hull": "выпуклая оболочка тора",
                 "polyhedron": "выпуклый многогранник",
                 "mesh": "сетка из файла"}
KIND_DESCRIPTIONS_RU = {
    "truncated_elliptic_cone": "прямой эллиптический конус (полуоси основания a, b, вершина на высоте h), усечённый "
                               "плоскостью body.plane (сохраняется часть без вершины)",
    "cone": "прямой эллиптический конус: полуоси основания a, b в плоскости z = 0, вершина при z = h",
    "cone_sector": "сектор эллиптического конуса шириной body.angle градусов (не более 180) вокруг оси",
    "cylinder": "прямой эллиптический цилиндр: полуоси a, b, от z = 0 до z = h",
    "cylinder_sector": "сектор эллиптического цилиндра шириной body.angle градусов (не более 180)",
    "prism": "прямая призма: основание — правильный многоугольник с body.sides сторонами, вписанный в эллипс a, b; "
             "высота h",
    "pyramid": "пирамида: основание — правильный многоугольник с body.sides сторонами, вписанный в эллипс a, b; "
               "вершина на высоте h",
    "ellipsoid": "эллипсоид с полуосями a, b, h / 2 с центром в начале координат (шар, если они равны), усечённый "
                 "плоскостями body.planes",
    "spherical_segment": "сегмент шара радиуса a: часть ниже плоскости z = body.cut",
    "ellipsoid_segment": "сегмент эллипсоида a, b, h / 2: часть ниже плоскости z = body.cut",
    "paraboloid_segment": "эллиптический параболоид z ≥ (x/a)² + (y/b)² до плоскости z = h, усечённый "
                          "плоскостями body.planes",
    "truncated_hyperboloid": "полость двуполостного гиперболоида (z/c)² − (x/a)² − (y/b)² ≥ 1 (c = body.cut — "
                             "высота вершины) до плоскости z = h, усечённая плоскостями body.planes",
    "torus_hull": "выпуклая оболочка тора с радиусом a и радиусом трубки b (ось z): два круга и внешняя "
                  "половина тора, усечённая плоскостями body.planes",
    "polyhedron": "выпуклый многогранник, заданный только плоскостями body.planes",
    "mesh": "произвольная сетка из файла body.file (OBJ, PLY, STL, glTF), отображаемая как есть",
}

SHORT_EN = {"lambert": "Lambert", "phong": "Phong", "blinn_phong": "Blinn-Phong", "cook_torrance": "Cook-Torrance"}
SHORT_RU = {"lambert": "Ламберт", "phong": "Фонг", "blinn_phong": "Блинн-Фонг", "cook_torrance": "Кук-Торренс"}


class Strings:
    """One language: ``t[key]``, names of models and choices, and its way of writing numbers."""

    def __init__(self, lang: str):
        self.lang = lang
        self.table = RU if lang == "ru" else EN
        self.models = MODEL_RU if lang == "ru" else MODEL_EN
        self.short_models = SHORT_RU if lang == "ru" else SHORT_EN
        self.kinds = KIND_NAMES_RU if lang == "ru" else KIND_NAMES_EN
        self.kind_descriptions = KIND_DESCRIPTIONS_RU if lang == "ru" else _kinds_en()
        self.names = NAMES_RU if lang == "ru" else NAMES_EN
        self.probe = PROBE_RU if lang == "ru" else PROBE_EN
        self.curve_labels = self.models

    def __getitem__(self, key: str) -> str:
        return self.table[key]

    def num(self, x, digits: int = 6) -> str:
        """A number as the report writes it: 6 significant digits, a true minus sign, the
        decimal comma in Russian; booleans as yes / no; None as a dash; lists bracketed."""
        if x is None:
            return self.table["none"]
        if isinstance(x, bool):
            return self.table["yes" if x else "no"]
        if isinstance(x, (list, tuple)):
            sep = "; " if self.lang == "ru" else ", "
            return "[" + sep.join(self.num(v, digits) for v in x) + "]"
        if isinstance(x, int):
            text = str(x)
        else:
            if not math.isfinite(x):  # never reached: every value is checked finite before
                raise ValueError(f"not a finite number: {x!r}")
            text = f"{x:.{digits}g}"
        text = text.replace("-", MINUS)
        return text.replace(".", ",") if self.lang == "ru" else text

    def translate_off_top(self, rest: str) -> str:
        """plots.draw_albedo's "off the top: 9.8 at 89.5 deg" in this language."""
        rest = rest.removeprefix("off the top: ")
        if self.lang == "ru":
            value, _, angle = rest.partition(" at ")
            rest = f"{value.replace('.', ',')} при {angle.replace(' deg', '').replace('.', ',')} град"
        return self.table["off_top"].format(rest=rest)


def _kinds_en() -> dict:
    from ..geometry.bodies import KINDS

    return KINDS


def strings(lang: str) -> Strings:
    return Strings(lang)
